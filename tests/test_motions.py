"""Motion families: joint limits, smoothness, and edge lengths that stay bounded under LBS."""
import numpy as np
import pytest
from helpers import assert_within_limits_and_smooth

from data_gen import (FAMILIES, SEEN_FAMILIES, UNSEEN_FAMILIES, Motion, frame_times, humanoid, pose, sample_motion,
                      sample_shape, shaped_rest)
from data_gen.bodies.human import DOFS, dofs_to_rotations
from data_gen.motions import AMPLITUDE

TIMES = frame_times(240)  # 8 s at 30 fps: several cycles of every family


def _samples(family, n, seed):
    rng = np.random.default_rng(seed)
    out = [Motion(family, {**sample_motion(rng, (family,)).params, "amp": AMPLITUDE[1]})]  # the widest
    out += [sample_motion(rng, (family,)) for _ in range(n - 1)]
    return out


def test_library_and_split():
    assert len(FAMILIES) >= 12
    assert set(SEEN_FAMILIES) | set(UNSEEN_FAMILIES) == set(FAMILIES)
    assert not set(SEEN_FAMILIES) & set(UNSEEN_FAMILIES)



@pytest.mark.parametrize("name", ["human", "quadruped", "hand"])
def test_every_family_has_a_typical_motion(name):
    from data_gen import domain

    dom = domain(name)
    for family in dom.families:
        freq = dom.motion.typical_freq(family)
        assert 0.05 < freq < 5  # Hz: a body's movement, not a vibration
        m = dom.motion.typical(family, phase=0.5)
        assert m.params == {"amp": 1.0, "freq": freq, "phase": 0.5, "side": 1} and m.family == family
    with pytest.raises(KeyError):
        dom.motion.typical_freq("moonwalk")


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_family_stays_within_joint_limits_and_is_smooth(family):
    for motion in _samples(family, 8, seed=11):
        # Measured at most 0.29 rad a frame (punch) and 0.089 rad second difference (kick's knee).
        assert_within_limits_and_smooth(motion, TIMES, DOFS, max_step=0.32, max_second=0.1)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_edge_lengths_stay_bounded(family):
    # No candy-wrapper collapse, no tearing: over every family, each edge stays within
    # [0.1, 2.6] x its rest length (measured 0.120 .. 2.34 on the small template at the
    # widest amplitude; the extremes are the back of the knee in a deep squat and the
    # armpit with the arms overhead in jumping jacks, where real skin folds and stretches).
    t = humanoid("small")
    e = t.edges()
    rng = np.random.default_rng(5)
    for motion in _samples(family, 3, seed=12):
        shape = sample_shape(rng)
        rest = shaped_rest(t, shape)[0]
        posed = pose(t, shape, motion, TIMES[::2])
        l0 = np.linalg.norm(rest[e[:, 0]] - rest[e[:, 1]], axis=-1)
        ratio = np.linalg.norm(posed[:, e[:, 0]] - posed[:, e[:, 1]], axis=-1) / l0
        assert 0.1 <= ratio.min() and ratio.max() <= 2.6, (ratio.min(), ratio.max())


def test_dofs_compose_to_rotations():
    rot = dofs_to_rotations({"left_knee.flex": np.full(4, 0.5)}, 4)
    assert rot.shape == (4, 22, 3, 3)
    np.testing.assert_allclose(rot @ rot.transpose(0, 1, 3, 2), np.tile(np.eye(3), (4, 22, 1, 1)), atol=1e-12)
    with pytest.raises(KeyError, match="unknown DOFs"):
        dofs_to_rotations({"left_knee.twirl": np.zeros(2)}, 2)


def test_knee_flexion_moves_the_foot_back_and_hip_flexion_moves_it_forward():
    # The sign conventions: Y up, facing +Z.
    t = humanoid("small")
    from data_gen import Shape

    def ankle(dofs):
        _, joints = pose(t, Shape(), None, rotations=dofs_to_rotations(dofs, 1), with_joints=True)
        return joints[0, 7]  # left_ankle

    rest = ankle({})
    assert ankle({"left_knee.flex": np.array([1.0])})[2] < rest[2] - 0.1
    assert ankle({"left_hip.flex": np.array([1.0])})[2] > rest[2] + 0.1


@pytest.mark.parametrize("name", ["human", "hand", "quadruped"])
def test_families_are_a_typed_registry_of_function_and_frequency(name):
    from data_gen import domain
    from data_gen.motions import Family

    dom = domain(name)
    t = np.linspace(0.0, 2.0, 7)
    for key, fam in dom.motion.library.items():
        assert isinstance(fam, Family) and fam.name == key
        # called bare, a family moves at its typical parameters; a given freq overrides it
        bare, typical = fam(t), fam.fn(t, amp=1.0, freq=fam.freq, phase=0.0, side=1)
        assert bare[0].keys() == typical[0].keys()
        for dof in bare[0]:
            np.testing.assert_array_equal(bare[0][dof], typical[0][dof])
        np.testing.assert_array_equal(bare[1], typical[1])
        faster = fam(t, freq=2.0 * fam.freq)[0]
        assert any(not np.array_equal(np.broadcast_to(faster[d], t.shape), np.broadcast_to(bare[0][d], t.shape))
                   for d in bare[0])
