"""The quadruped domain: one closed template, a dog-to-horse shape space, gaits within limits."""
import itertools

import numpy as np
import pytest
import trimesh
from helpers import assert_within_limits_and_smooth
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from data_gen.bodies import quadruped as q
from data_gen.motions import AMPLITUDE, FREQUENCY, frame_times
from data_gen.skeleton import forward_kinematics, linear_blend_skinning, posed_joints

TIMES = frame_times(120)  # 4 s at 30 fps: two or more cycles of every family but sit (one)
J = {n: i for i, n in enumerate(q.JOINT_NAMES)}
# Under LBS every edge stays within [0.15, 2.5] x its rest length and no triangle collapses
# (each keeps over 1% of its rest area). Measured over extreme shapes (all 256 corners of the
# space and random ones), every family at the widest amplitude: edges 0.22 .. 2.06 (the back
# of the stifle in a full sit; the root of a lifted, wagging tail), triangle areas down to
# 0.032 (a sliver at the back of the stifle in a full sit, long legs).
EDGE_RATIO = (0.15, 2.5)
MIN_AREA_RATIO = 0.01


@pytest.fixture(scope="module")
def tmpl():
    return q.template()


def _extreme(signs):
    return q.QuadrupedShape(**{k: m + s * q.TRUNCATION * sd for (k, (m, sd)), s in zip(q.DISTRIBUTION.items(), signs)})


def _shapes(seed, n_extreme=4, n_sampled=3):
    rng = np.random.default_rng(seed)
    n = len(q.DISTRIBUTION)
    out = [q.QuadrupedShape(), _extreme([1] * n), _extreme([-1] * n)]
    out += [_extreme(rng.choice([-1, 1], size=n)) for _ in range(n_extreme)]
    return out + [q.sample_shape(rng) for _ in range(n_sampled)]


def _widest(family, seed, n=4):
    """Motions at the widest amplitude, the slowest and fastest speeds, random phases, both sides."""
    rng = np.random.default_rng(seed)
    default = q.Motion.typical_freq(family)
    return [q.Motion(family, {"amp": AMPLITUDE[1], "freq": default * FREQUENCY[k % 2],
                              "phase": float(rng.uniform(0, 2 * np.pi)), "side": 1 - 2 * (k // 2 % 2)})
            for k in range(n)]


def _areas(v, faces):
    """Triangle areas (..., F) of vertices (..., N, 3)."""
    a, b, c = (v[..., faces[:, i], :] for i in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=-1)


def _check_posed(t, rest, posed):
    """Posed (T, N, 3) is finite, no triangle collapsed, every edge within EDGE_RATIO."""
    assert np.isfinite(posed).all()
    e = t.edges()
    l0 = np.linalg.norm(rest[e[:, 0]] - rest[e[:, 1]], axis=-1)
    ratio = np.linalg.norm(posed[:, e[:, 0]] - posed[:, e[:, 1]], axis=-1) / l0
    assert EDGE_RATIO[0] <= ratio.min() and ratio.max() <= EDGE_RATIO[1], (ratio.min(), ratio.max())
    assert (_areas(posed, t.faces) / _areas(rest, t.faces)).min() > MIN_AREA_RATIO


def _joints(t, shape, dofs):
    """Posed joints (J, 3) of a shaped animal for one frame of DOFs {name: float}."""
    _, sk = q.shaped_rest(t, shape)
    rot = q.dofs_to_rotations({k: np.array([v]) for k, v in dofs.items()}, 1)
    return posed_joints(forward_kinematics(sk, rot), sk)[0]


# ---- skeleton and template -------------------------------------------------------------------

def test_skeleton_layout_and_conventions():
    sk = q.rest_skeleton()
    assert q.NAME == "quadruped" and sk.names == q.JOINT_NAMES and sk.parents == q.PARENTS
    assert q.PARENTS.count(-1) == 1 and all(p < i for i, p in enumerate(q.PARENTS))
    for side in ("left_", "right_"):
        for chain in (("shoulder", "elbow", "wrist", "front_paw"), ("hip", "knee", "hock", "hind_paw")):
            names = [side + n for n in chain]
            assert all(q.PARENTS[J[b]] == J[a] for a, b in zip(names, names[1:]))
    r = dict(zip(sk.names, sk.rest_joints))
    assert r["head"][2] > r["chest"][2] > r["spine"][2] > r["pelvis"][2] > r["tail3"][2]  # head to +Z
    assert r["head"][1] > r["neck2"][1] > r["neck1"][1] > r["chest"][1]
    assert r["left_shoulder"][0] > 0 > r["right_shoulder"][0] and r["left_hip"][0] > 0  # left is +X
    for paw, top in (("front_paw", "shoulder"), ("hind_paw", "hip")):  # legs straight down
        d = r["left_" + paw] - r["left_" + top]
        assert d[1] < -0.55 * q.MEAN_WITHERS and np.hypot(d[0], d[2]) < 0.1 * -d[1]


def test_template_is_one_closed_genus0_mesh_with_sane_weights(tmpl):
    mesh = trimesh.Trimesh(tmpl.vertices, tmpl.faces, process=False)
    assert tmpl.num_vertices == 1200 == q.RESOLUTIONS["small"].vertices
    assert mesh.is_watertight and mesh.euler_number == 2  # closed, genus 0
    assert len(mesh.split(only_watertight=False)) == 1
    assert mesh.volume > 0  # outward normals
    assert abs(tmpl.vertices[:, 1].min()) < 0.01  # standing on the floor
    size = np.ptp(tmpl.vertices, axis=0)
    assert size[2] > size[1] > size[0]  # longer than tall, taller than wide
    w = tmpl.weights
    assert w.shape == (1200, len(q.JOINT_NAMES)) and np.all(w >= 0)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    # Every joint moves some vertices mostly (measured: at least 0.36, the tail root).
    assert w.max(axis=0).min() > 0.3, dict(zip(q.JOINT_NAMES, w.max(axis=0).round(2)))
    assert {p.owner for p in q.primitives(q.rest_skeleton())} == set(range(len(q.JOINT_NAMES)))


def test_rest_pose_reproduces_the_template(tmpl):
    g = forward_kinematics(tmpl.skeleton, q.dofs_to_rotations({}, 2))
    np.testing.assert_allclose(linear_blend_skinning(tmpl.vertices, tmpl.weights, g)[1], tmpl.vertices, atol=1e-12)


# ---- shape space ------------------------------------------------------------------------------

def test_shape_sampling_stays_within_the_truncation():
    assert len(q.DISTRIBUTION) >= 6 and q.TRUNCATION == 2.5
    assert q.QuadrupedShape().to_dict() == {k: m for k, (m, _) in q.DISTRIBUTION.items()}
    rng = np.random.default_rng(0)
    shapes = [q.sample_shape(rng) for _ in range(500)]
    for name, (mean, sd) in q.DISTRIBUTION.items():
        v = np.array([s.to_dict()[name] for s in shapes])
        assert np.isfinite(v).all()
        assert mean - q.TRUNCATION * sd - 1e-12 <= v.min() and v.max() <= mean + q.TRUNCATION * sd + 1e-12
        assert abs(v.mean() - mean) < 0.15 * sd and 0.8 * sd < v.std() < 1.05 * sd
    heights = np.array([s.withers_height for s in shapes])
    assert heights.min() < 0.45 and heights.max() > 0.85  # small dog .. pony


def test_shaped_rest_stands_on_four_paws_and_is_not_inverted(tmpl):
    base = trimesh.Trimesh(tmpl.vertices, tmpl.faces, process=False)
    paws = [J[s + p] for s in ("left_", "right_") for p in ("front_paw", "hind_paw")]
    for shape in _shapes(1):
        verts, sk = q.shaped_rest(tmpl, shape)
        assert np.isfinite(verts).all() and np.isfinite(sk.rest_joints).all()
        assert abs(verts[:, 1].min()) < 1e-12
        assert np.ptp(sk.rest_joints[paws, 1]) < 1e-9  # all four paws at one height
        # the withers: the top of the back just behind the chest joint (measured within 0.4%)
        chest_z, size = sk.rest_joints[J["chest"], 2], shape.withers_height / q.MEAN_WITHERS
        withers = verts[(verts[:, 2] > chest_z - 0.1 * size) & (verts[:, 2] < chest_z), 1].max()
        assert abs(withers / shape.withers_height - 1) < 0.02, (withers, shape.withers_height)
        mesh = trimesh.Trimesh(verts, tmpl.faces, process=False)
        assert np.sum(mesh.face_normals * base.face_normals, axis=1).min() > 0.0, shape
        # relative to the uniform scale: measured at least 0.32 (the thinnest legs)
        assert (mesh.area_faces / base.area_faces).min() / size**2 > 0.2


def test_shape_parameters_act_where_they_say(tmpl):
    def joints(**kw):
        return dict(zip(q.JOINT_NAMES, q.shaped_rest(tmpl, q.QuadrupedShape(**kw))[1].rest_joints))

    mean = joints()
    leggy = joints(leg_length=1.2)  # at the same withers height
    assert leggy["pelvis"][1] > mean["pelvis"][1] + 0.01
    for j in (leggy, mean):
        j["leg"] = np.linalg.norm(j["left_front_paw"] - j["left_shoulder"])
    assert leggy["leg"] > 1.05 * mean["leg"]
    long_body = joints(body_length=1.15)
    assert long_body["chest"][2] - long_body["pelvis"][2] > 1.1 * (mean["chest"][2] - mean["pelvis"][2])
    assert joints(neck_length=1.25)["head"][1] > mean["head"][1] + 0.03
    assert joints(tail_length=1.3)["tail3"][2] < mean["tail3"][2] - 0.03
    big = joints(withers_height=1.3)
    np.testing.assert_allclose(big["head"], mean["head"] * 1.3 / q.MEAN_WITHERS, rtol=1e-9)


def test_scale_contains_every_shape_at_rest_and_posed(tmpl):
    lo, hi = q.SCALE
    assert np.isclose(hi, 10 * lo)
    corners = [_extreme(s) for s in itertools.product([-1, 1], repeat=len(q.DISTRIBUTION))]
    rest = sorted(corners + _shapes(2), key=lambda s: np.ptp(q.shaped_rest(tmpl, s)[0], axis=0).max())
    sides = [np.ptp(q.shaped_rest(tmpl, s)[0], axis=0).max() for s in (rest[0], rest[-1])]
    for shape in rest[:3] + rest[-3:]:  # the smallest and largest animals, in every motion
        for family in q.FAMILIES:
            for motion in _widest(family, 3, 2):
                sides.extend(np.ptp(q.pose(tmpl, shape, motion, TIMES[::4]), axis=1).max(axis=1))
    # measured 0.43 m (a 0.35 m dog, long legs, short body) .. 2.80 m (a 0.95 m animal, short
    # legs, long body, neck and tail, wagging)
    assert lo <= min(sides) and max(sides) <= hi, (min(sides), max(sides))


# ---- DOFs and motions -------------------------------------------------------------------------

def test_dofs_compose_to_rotations_and_mirror():
    for name, (axis, (low, high)) in q.DOFS.items():
        assert name.split(".")[0] in J and np.isclose(np.linalg.norm(axis), 1.0) and low < 0 < high
    rot = q.dofs_to_rotations({"left_hip.swing": np.full(3, 0.5), "neck1.turn": np.full(3, 0.3)}, 3)
    assert rot.shape == (3, len(q.JOINT_NAMES), 3, 3)
    np.testing.assert_allclose(rot @ rot.transpose(0, 1, 3, 2), np.tile(np.eye(3), (3, len(q.JOINT_NAMES), 1, 1)),
                               atol=1e-12)
    with pytest.raises(KeyError, match="unknown DOFs"):
        q.dofs_to_rotations({"left_knee.twirl": np.zeros(2)}, 2)


def test_dof_signs_mean_what_they_say(tmpl):
    shape = q.QuadrupedShape()
    rest = _joints(tmpl, shape, {})

    def moved(dofs, joint):
        return _joints(tmpl, shape, dofs)[J[joint]] - rest[J[joint]]

    assert moved({"left_hip.swing": 0.5}, "left_hind_paw")[2] > 0.1  # swing: paw forward
    assert moved({"right_shoulder.swing": 0.5}, "right_front_paw")[2] > 0.1
    assert moved({"left_knee.flex": 0.8}, "left_hind_paw")[2] < -0.05  # stifle: shin back
    assert moved({"left_hock.flex": 0.8}, "left_hind_paw")[2] > 0.02  # hock: cannon forward
    assert moved({"left_wrist.flex": 0.8}, "left_front_paw")[2] < -0.02  # carpus: paw back
    assert moved({"left_hip.abduct": 0.3}, "left_hind_paw")[0] > 0.05  # outwards on either side
    assert moved({"right_hip.abduct": 0.3}, "right_hind_paw")[0] < -0.05
    assert moved({"neck1.turn": 0.5}, "head")[0] > 0.03  # turn: to the left
    assert moved({"neck1.flex": 0.5}, "head")[1] < -0.05  # flex: head down
    assert moved({"tail1.wag": 0.5}, "tail3")[0] > 0.03  # wag: to the left
    assert moved({"tail1.lift": 0.5}, "tail3")[1] > 0.05
    assert moved({"pelvis.pitch": 0.3}, "chest")[1] > 0.1  # nose up
    assert moved({"spine.flex": 0.3}, "chest")[1] < -0.03  # the back rounds


def test_split_covers_the_families():
    assert {"walk", "trot", "gallop", "sit", "head_turn", "tail_wag"} <= set(q.FAMILIES)
    assert set(q.SEEN_FAMILIES) | set(q.UNSEEN_FAMILIES) == set(q.FAMILIES)
    assert not set(q.SEEN_FAMILIES) & set(q.UNSEEN_FAMILIES) and len(q.UNSEEN_FAMILIES) >= 2
    rng = np.random.default_rng(4)
    for families in (q.SEEN_FAMILIES, q.UNSEEN_FAMILIES):
        for _ in range(20):
            m = q.sample_motion(rng, families)
            default = q.Motion.typical_freq(m.family)
            assert m.family in families and AMPLITUDE[0] <= m.params["amp"] <= AMPLITUDE[1]
            assert FREQUENCY[0] * default <= m.params["freq"] <= FREQUENCY[1] * default
            assert 0 <= m.params["phase"] < 2 * np.pi and m.params["side"] in (-1, 1)


@pytest.mark.parametrize("family", sorted(q.FAMILIES))
def test_family_stays_within_limits_and_is_smooth(family):
    for motion in _widest(family, 11, 8):
        # Measured at most 0.24 rad a frame and 0.15 rad second difference (the carpus
        # folding in a fast trot or gallop, ~14 frames a stride at 30 fps).
        root = assert_within_limits_and_smooth(motion, TIMES, q.DOFS, max_step=0.3, max_second=0.2)
        assert np.abs(root).max() < 0.4
        assert np.abs(np.diff(root, axis=0)).max() < 0.02  # metres a frame


def test_gaits_have_their_footfall_patterns():
    f = 1.0

    def swing(family, leg, times=TIMES):
        front = "front" in leg
        d = q.FAMILIES[family](times, freq=f)[0]
        return d[leg.split()[0] + ("_shoulder.swing" if front else "_hip.swing")]

    # trot: diagonal pairs together, the pairs half a cycle apart
    np.testing.assert_allclose(swing("trot", "left front"), swing("trot", "right hind"), atol=1e-12)
    np.testing.assert_allclose(swing("trot", "right front"), -swing("trot", "right hind"), atol=1e-12)
    # walk: lateral sequence, each foot a quarter cycle after the previous: LH, LF, RH, RF
    seq = ["left hind", "left front", "right hind", "right front"]
    for a, b in zip(seq, seq[1:] + seq[:1]):
        np.testing.assert_allclose(swing("walk", b, TIMES + 0.25 / f), swing("walk", a), atol=1e-12)
    # gallop: hind pair, then fore pair, with the back flexing and a bob once per stride
    d, root = q.FAMILIES["gallop"](TIMES, freq=f)
    assert np.ptp(d["spine.flex"]) > 0.3 and np.ptp(root[:, 1]) > 0.03
    spectrum = np.abs(np.fft.rfft(root[:, 1] - root[:, 1].mean()))
    assert np.argmax(spectrum) == round(f * len(TIMES) / 30)  # one bob per stride


def test_sit_folds_the_hind_legs_with_the_forelegs_upright(tmpl):
    shape = q.QuadrupedShape()
    motion = q.Motion("sit", {"amp": 1.0, "freq": 0.25, "phase": 0.0, "side": 1})
    full = np.array([2.0])  # half a cycle: fully down
    _, sk = q.shaped_rest(tmpl, shape)
    g = forward_kinematics(sk, motion.rotations(full), motion.root_translation(full) * shape.size)
    j = posed_joints(g, sk)[0]
    leg = j[J["left_front_paw"]] - j[J["left_shoulder"]]
    assert np.arctan2(np.hypot(leg[0], leg[2]), -leg[1]) < 0.1  # vertical forelegs
    assert j[J["pelvis"]][1] < 0.7 * sk.rest_joints[J["pelvis"]][1]  # the rump goes down
    assert j[J["left_knee"]][2] > j[J["left_hip"]][2] + 0.1  # the thigh points forward
    assert j[:, 1].min() > -0.03 and j[J["left_front_paw"], 1] < 0.1  # on, not through, the floor


@pytest.mark.parametrize("family", sorted(q.FAMILIES))
def test_posed_meshes_are_finite_and_not_degenerate(tmpl, family):
    for shape, motion in zip(_shapes(5, 3, 2), _widest(family, 12, 8) * 2):
        _check_posed(tmpl, q.shaped_rest(tmpl, shape)[0], q.pose(tmpl, shape, motion, TIMES[::3]))


def test_same_seed_same_shape_and_motion(tmpl):
    a, b, c = (np.random.default_rng(s) for s in (7, 7, 8))
    sa, sb, sc = q.sample_shape(a), q.sample_shape(b), q.sample_shape(c)
    ma, mb, mc = q.sample_motion(a), q.sample_motion(b), q.sample_motion(c)
    assert sa == sb and ma == mb and (sa != sc or ma != mc)
    np.testing.assert_array_equal(q.pose(tmpl, sa, ma, TIMES[:5]), q.pose(tmpl, sb, mb, TIMES[:5]))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(z=st.lists(st.floats(-q.TRUNCATION, q.TRUNCATION), min_size=len(q.DISTRIBUTION), max_size=len(q.DISTRIBUTION)),
       family=st.sampled_from(sorted(q.FAMILIES)), times=st.lists(st.floats(0.0, 8.0), min_size=1, max_size=4),
       amp=st.floats(*AMPLITUDE), speed=st.floats(*FREQUENCY), phase=st.floats(0.0, 2 * np.pi),
       side=st.sampled_from([-1, 1]))
def test_any_shape_family_and_time_gives_a_sound_mesh(tmpl, z, family, times, amp, speed, phase, side):
    shape = q.QuadrupedShape(**{k: m + sd * zi for (k, (m, sd)), zi in zip(q.DISTRIBUTION.items(), z)})
    motion = q.Motion(family, {"amp": amp, "freq": q.Motion.typical_freq(family) * speed,
                               "phase": phase, "side": side})
    posed = q.pose(tmpl, shape, motion, np.array(times))
    assert posed.shape == (len(times), tmpl.num_vertices, 3) and posed.dtype == np.float64
    _check_posed(tmpl, q.shaped_rest(tmpl, shape)[0], posed)
    assert q.SCALE[0] <= np.ptp(posed, axis=1).max() <= q.SCALE[1]
