"""The hand domain: one closed 1,200-vertex hand, separate fingers, sane weights, a bounded
shape space, motions within anatomical limits, and meshes that stay whole when posed."""
import numpy as np
import pytest
import trimesh
from helpers import assert_within_limits_and_smooth
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from data_gen.bodies import hand
from data_gen.motions import AMPLITUDE, FREQUENCY, frame_times
from data_gen.skeleton import forward_kinematics, linear_blend_skinning, posed_joints

TIMES = frame_times(120)  # 4 s at 30 fps: at least one cycle of every family
J = hand.JOINT_INDEX


@pytest.fixture(scope="module")
def tmpl():
    return hand.template("small")


def _extreme(signs):
    items = zip(hand.DISTRIBUTION.items(), signs)
    return hand.HandShape(**{k: m + s * hand.TRUNCATION * sd for (k, (m, sd)), s in items})


def _widest(family, rng):
    """A random motion of `family` at the widest sampled amplitude."""
    return hand.Motion(family, {**hand.sample_motion(rng, (family,)).params, "amp": AMPLITUDE[1]})


def _areas(v, faces):
    tri = v[..., faces, :]
    return np.linalg.norm(np.cross(tri[..., 1, :] - tri[..., 0, :], tri[..., 2, :] - tri[..., 0, :]), axis=-1) / 2


def _edge_ratios(tmpl, shape, frames):
    e = tmpl.edges()
    rest = hand.shaped_rest(tmpl, shape)[0]
    l0 = np.linalg.norm(rest[e[:, 0]] - rest[e[:, 1]], axis=-1)
    return np.linalg.norm(frames[..., e[:, 0], :] - frames[..., e[:, 1], :], axis=-1) / l0


# ---- template -------------------------------------------------------------------------

def test_template_is_one_closed_hand_sized_mesh(tmpl):
    mesh = trimesh.Trimesh(tmpl.vertices, tmpl.faces, process=False)
    assert tmpl.num_vertices == 1200
    assert mesh.is_watertight and mesh.euler_number == 2  # closed, genus 0
    assert len(mesh.split(only_watertight=False)) == 1
    assert mesh.volume > 0  # outward-facing
    assert 0.18 <= tmpl.vertices[:, 1].max() <= 0.20  # wrist joint (origin) to middle fingertip, metres
    assert tmpl.weights.shape == (1200, 16) and len(hand.JOINT_NAMES) == len(hand.PARENTS) == 16


def test_skeleton_layout_and_orientation():
    sk = hand.rest_skeleton()
    assert sk.names == hand.JOINT_NAMES and sk.parents[0] == -1
    r = dict(zip(sk.names, sk.rest_joints))
    np.testing.assert_allclose(r["wrist"], 0.0)
    for f in ("index", "middle", "ring", "pinky"):  # fingers point +Y
        assert r[f + "_dip"][1] > r[f + "_pip"][1] > r[f + "_mcp"][1] > 0.05
    assert r["index_mcp"][0] < r["middle_mcp"][0] < r["ring_mcp"][0] < r["pinky_mcp"][0]
    assert r["thumb_ip"][0] < r["thumb_mcp"][0] < r["index_mcp"][0]  # a right hand: the thumb towards -X


def test_fingers_are_separate_surfaces(tmpl):
    # A slice 3 cm above the middle knuckle cuts four separate fingers (not one webbed
    # paddle); one at the thumb's last joint cuts the thumb apart from the palm.
    mesh = trimesh.Trimesh(tmpl.vertices, tmpl.faces, process=False)
    r = dict(zip(hand.JOINT_NAMES, tmpl.skeleton.rest_joints))
    loops = mesh.section(plane_origin=[0, r["middle_mcp"][1] + 0.03, 0], plane_normal=[0, 1, 0]).discrete
    assert len(loops) == 4
    assert len(mesh.section(plane_origin=r["thumb_ip"], plane_normal=[0, 1, 0]).discrete) >= 2


def test_weights_are_normalised_and_every_joint_owns_vertices(tmpl):
    w = tmpl.weights
    assert np.all(w >= 0)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    # every joint, the fingertip phalanges too (measured: the weakest, pinky_pip, 0.57)
    assert np.all(w.max(axis=0) > 0.5), dict(zip(hand.JOINT_NAMES, w.max(axis=0).round(2)))
    rest = tmpl.skeleton.rest_joints
    nearest = np.argmin(np.linalg.norm(tmpl.vertices[:, None] - rest[None], axis=-1), axis=1)
    for f, names in hand.CHAINS.items():  # each fingertip follows its digit's last joint...
        last = J[f"{f}_{names[2]}"]
        near = np.flatnonzero(nearest == last)
        tip = near[np.argmax(tmpl.vertices[near] @ (rest[last] - rest[J[f"{f}_{names[1]}"]]))]
        # measured 0.82 (index) .. 0.95; the rest is the digit's middle joint, never a neighbour
        assert w[tip, last] > 0.75 and w[tip, [J[f"{f}_{n}"] for n in names]].sum() > 0.99, (f, w[tip])


def test_primitives_are_owned_by_every_joint():
    assert {p.owner for p in hand.primitives(hand.rest_skeleton())} == set(range(16))


def test_rest_pose_and_mean_shape_reproduce_the_template(tmpl):
    g = forward_kinematics(tmpl.skeleton, np.tile(np.eye(3), (2, 16, 1, 1)))
    np.testing.assert_allclose(linear_blend_skinning(tmpl.vertices, tmpl.weights, g)[1], tmpl.vertices, atol=1e-12)
    verts, sk = hand.shaped_rest(tmpl, hand.HandShape(hand_length=tmpl.vertices[:, 1].max()))
    np.testing.assert_allclose(verts, tmpl.vertices, atol=1e-12)
    np.testing.assert_allclose(sk.rest_joints, tmpl.skeleton.rest_joints, atol=1e-12)


def test_template_build_is_deterministic_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("LART_MINI_CACHE", str(tmp_path))
    hand.template.cache_clear()  # the in-process memo: build from the (empty) disk cache
    a = hand.template()
    files = list(tmp_path.glob("hand-small-*.npz"))
    assert len(files) == 1
    hand.template.cache_clear()  # the in-process memo: build from the (empty) disk cache
    files[0].unlink()  # rebuild from scratch, not from the cache
    b = hand.template()
    for field in ("vertices", "faces", "weights"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


# ---- shapes ---------------------------------------------------------------------------

def test_shape_sampling_stays_within_the_truncation():
    assert len(hand.DISTRIBUTION) >= 6 and hand.TRUNCATION == 2.5
    rng = np.random.default_rng(0)
    shapes = [hand.sample_shape(rng) for _ in range(500)]
    for name, (mean, sd) in hand.DISTRIBUTION.items():
        v = np.array([getattr(s, name) for s in shapes])
        assert mean - hand.TRUNCATION * sd - 1e-12 <= v.min() and v.max() <= mean + hand.TRUNCATION * sd + 1e-12
        assert abs(v.mean() - mean) < 0.25 * sd and 0.7 * sd < v.std() < 1.1 * sd
    assert shapes[0].to_dict() == {f: getattr(shapes[0], f) for f in hand.DISTRIBUTION}


def test_shapes_are_finite_unflipped_and_inside_scale(tmpl):
    lo, hi = hand.SCALE
    assert hi == pytest.approx(10 * lo)
    rng = np.random.default_rng(1)
    base = trimesh.Trimesh(tmpl.vertices, tmpl.faces, process=False)
    length = tmpl.vertices[:, 1].max()
    candidates = [_extreme(rng.choice([-1, 1], size=len(hand.DISTRIBUTION))) for _ in range(12)]
    candidates += [hand.sample_shape(rng) for _ in range(12)]
    for shape in candidates:
        verts, sk = hand.shaped_rest(tmpl, shape)
        assert np.isfinite(verts).all() and np.isfinite(sk.rest_joints).all()
        assert verts[:, 1].max() == pytest.approx(shape.hand_length, abs=1e-12)  # the length is exact
        assert lo < np.ptp(verts, axis=0).max() < hi
        mesh = trimesh.Trimesh(verts, tmpl.faces, process=False)
        # None flipped or collapsed, no part blown up; measured over all 64 corners of the
        # truncated box: normals turn by at most 22 degrees (dot 0.93), areas >= 0.38 x, and
        # the volume per cubed length 0.55 .. 1.74 x the template's.
        assert np.sum(mesh.face_normals * base.face_normals, axis=1).min() > 0.5, shape
        assert (mesh.area_faces / base.area_faces).min() > 0.25
        assert 0.45 < mesh.volume / base.volume / (shape.hand_length / length) ** 3 < 2.0


def test_shape_parameters_act_where_they_say(tmpl):
    def joints(**kw):
        return dict(zip(hand.JOINT_NAMES, hand.shaped_rest(tmpl, hand.HandShape(**kw))[1].rest_joints))

    wide, narrow = joints(palm_width=1.1), joints(palm_width=0.9)
    assert wide["pinky_mcp"][0] - wide["index_mcp"][0] > narrow["pinky_mcp"][0] - narrow["index_mcp"][0] + 0.005
    long, short = joints(finger_length=1.1), joints(finger_length=0.9)
    assert long["middle_mcp"][1] < short["middle_mcp"][1]  # same hand length: longer fingers, shorter palm
    assert np.linalg.norm(joints(thumb_length=1.1)["thumb_ip"] - joints(thumb_length=0.9)["thumb_ip"]) > 0.005


def test_same_seed_same_shape_and_motion():
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    assert hand.sample_shape(a) == hand.sample_shape(b)
    ma, mb = hand.sample_motion(a), hand.sample_motion(b)
    assert ma == mb
    np.testing.assert_array_equal(ma.rotations(TIMES[:5]), mb.rotations(TIMES[:5]))
    assert hand.sample_shape(np.random.default_rng(8)) != hand.sample_shape(np.random.default_rng(7))


# ---- motions --------------------------------------------------------------------------

def test_library_and_split():
    assert {"fist", "point", "grasp", "spread", "wave", "count"} <= set(hand.FAMILIES)
    assert set(hand.SEEN_FAMILIES) | set(hand.UNSEEN_FAMILIES) == set(hand.FAMILIES)
    assert not set(hand.SEEN_FAMILIES) & set(hand.UNSEEN_FAMILIES)
    assert len(hand.UNSEEN_FAMILIES) >= 2
    rng = np.random.default_rng(2)
    assert {hand.sample_motion(rng).family for _ in range(200)} == set(hand.SEEN_FAMILIES)


def test_dofs_are_unit_axes_with_ordered_limits_and_compose_to_rotations():
    for name, (axis, (low, high)) in hand.DOFS.items():
        assert name.split(".")[0] in J and np.linalg.norm(axis) == pytest.approx(1.0) and low < high
    assert {n.split(".")[0] for n in hand.DOFS} == set(hand.JOINT_NAMES)  # every joint can move
    dofs = {n: np.full(4, 0.5 * sum(lim)) for n, (_, lim) in hand.DOFS.items()}
    rot = hand.dofs_to_rotations(dofs, 4)
    assert rot.shape == (4, 16, 3, 3)
    np.testing.assert_allclose(rot @ rot.transpose(0, 1, 3, 2), np.tile(np.eye(3), (4, 16, 1, 1)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0)
    with pytest.raises(KeyError, match="unknown DOFs"):
        hand.dofs_to_rotations({"index_mcp.twirl": np.zeros(2)}, 2)


def test_flexion_curls_towards_the_palm_and_abduction_spreads(tmpl):
    # The sign conventions: the palm faces -Z, the thumb is towards -X.
    def joint(name, dofs):
        rot = hand.dofs_to_rotations({k: np.array([v]) for k, v in dofs.items()}, 1)
        return posed_joints(forward_kinematics(tmpl.skeleton, rot), tmpl.skeleton)[0, J[name]]

    rest = {n: joint(n, {}) for n in hand.JOINT_NAMES}
    for f in ("index", "middle", "ring", "pinky"):
        assert joint(f + "_dip", {f + "_mcp.flex": 1.0})[2] < rest[f + "_dip"][2] - 0.02
    assert joint("middle_dip", {"wrist.flex": 0.8})[2] < -0.05
    assert joint("index_dip", {"index_mcp.abduct": 0.3})[0] < rest["index_dip"][0] - 0.01  # away from the middle
    assert joint("pinky_dip", {"pinky_mcp.abduct": 0.3})[0] > rest["pinky_dip"][0] + 0.01
    assert joint("thumb_ip", {"thumb_cmc.flex": 0.8})[0] > rest["thumb_ip"][0] + 0.02  # across the palm
    assert joint("thumb_ip", {"thumb_cmc.abduct": 0.8})[2] < rest["thumb_ip"][2] - 0.02  # off the palm


@pytest.mark.parametrize("family", sorted(hand.FAMILIES))
def test_family_stays_within_joint_limits_and_is_smooth(family):
    rng = np.random.default_rng(11)
    for motion in [_widest(family, rng) for _ in range(4)] + [hand.sample_motion(rng, (family,)) for _ in range(4)]:
        # Measured at most 0.24 rad a frame (count, a finger rising in 0.4 s) and 0.057 rad
        # second difference (count).
        root = assert_within_limits_and_smooth(motion, TIMES, hand.DOFS, max_step=0.3, max_second=0.08)
        assert np.abs(root).max() < 0.05


@pytest.mark.parametrize("family", sorted(hand.FAMILIES))
def test_posed_hands_stay_whole_and_inside_scale(tmpl, family):
    # Each edge stays within [0.15, 2.4] x its rest length and no face shrinks below 3% of
    # its rest area (measured over these samples: 0.25 .. 1.87 and 8%, at the palm side of
    # a fully flexed pip in count and fist, where real skin folds; the back stretches).
    rng = np.random.default_rng(5)
    lo, hi = hand.SCALE
    for motion in [_widest(family, rng) for _ in range(3)]:
        shape = hand.sample_shape(rng)
        frames = hand.pose(tmpl, shape, motion, TIMES[::2])
        assert frames.shape == (len(TIMES[::2]), 1200, 3) and frames.dtype == np.float64
        assert np.isfinite(frames).all()
        ratio = _edge_ratios(tmpl, shape, frames)
        assert 0.15 <= ratio.min() and ratio.max() <= 2.4, (ratio.min(), ratio.max())
        area = _areas(frames, tmpl.faces) / _areas(hand.shaped_rest(tmpl, shape)[0], tmpl.faces)
        assert area.min() > 0.03, area.min()
        sides = np.ptp(frames, axis=1).max(axis=1)
        assert lo < sides.min() and sides.max() < hi


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=st.builds(hand.HandShape, **{n: st.floats(m - hand.TRUNCATION * sd, m + hand.TRUNCATION * sd)
                                          for n, (m, sd) in hand.DISTRIBUTION.items()}),
       family=st.sampled_from(sorted(hand.FAMILIES)), amp=st.floats(*AMPLITUDE), freq=st.floats(*FREQUENCY),
       phase=st.floats(0, 2 * np.pi), side=st.sampled_from([-1, 1]), start=st.floats(0, 8))
def test_any_shape_and_motion_in_range_gives_a_finite_non_degenerate_hand(tmpl, shape, family, amp, freq, phase,
                                                                          side, start):
    motion = hand.Motion(family, {"amp": amp, "freq": hand.Motion.typical_freq(family) * freq,
                                  "phase": phase, "side": side})
    frames = hand.pose(tmpl, shape, motion, frame_times(3, start=start))
    assert frames.shape == (3, 1200, 3) and np.isfinite(frames).all()
    assert _areas(frames, tmpl.faces).min() > 1e-9  # no collapsed triangle (rest: >= 2.8e-7 m^2)
    ratio = _edge_ratios(tmpl, shape, frames)
    assert 0.1 < ratio.min() and ratio.max() < 3.0  # no edge torn or crushed
    assert hand.SCALE[0] < np.ptp(frames, axis=1).max() < hand.SCALE[1]
