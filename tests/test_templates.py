"""Templates: exact vertex counts, closed connected meshes, human proportions, sane weights."""
import numpy as np
import pytest
import trimesh

from data_gen import JOINT_NAMES, PARENTS, humanoid
from data_gen.bodies.human import primitives, rest_skeleton
from data_gen.skeleton import forward_kinematics, linear_blend_skinning

COUNTS = {"small": 1200, "smpl": 6890, "detailed": 28000}


@pytest.mark.parametrize("resolution", ["small", "smpl", "detailed"])
def test_template_is_one_closed_human_sized_mesh(resolution):
    t = humanoid(resolution)
    mesh = trimesh.Trimesh(t.vertices, t.faces, process=False)
    assert t.num_vertices == COUNTS[resolution]
    assert mesh.is_watertight and mesh.euler_number == 2  # closed, genus 0
    assert len(mesh.split(only_watertight=False)) == 1
    assert mesh.volume > 0  # outward-facing
    height = np.ptp(t.vertices[:, 1])
    assert 1.5 <= height <= 1.95
    assert t.weights.shape == (t.num_vertices, 22)


def test_detailed_template_has_surface_detail():
    # Cloth-like folds (3 mm amplitude) stand off the plain SMPL-sized surface; without
    # them the two would differ by meshing error only (well under 1 mm). Measured: 90th
    # percentile 2.3 mm.
    smooth = humanoid("smpl")
    surface = trimesh.Trimesh(smooth.vertices, smooth.faces, process=False)
    _, dist, _ = trimesh.proximity.closest_point(surface, humanoid("detailed").vertices[::4])
    assert np.percentile(dist, 90) > 0.0015


def test_skeleton_has_smpl_layout():
    sk = rest_skeleton()
    assert sk.names == JOINT_NAMES and sk.parents == PARENTS and len(JOINT_NAMES) == 22
    r = dict(zip(sk.names, sk.rest_joints))
    assert r["head"][1] > r["neck"][1] > r["spine3"][1] > r["pelvis"][1] > r["left_knee"][1]
    assert r["left_shoulder"][0] > 0 > r["right_shoulder"][0]  # left is +X


@pytest.mark.parametrize("resolution", ["small", "smpl"])
def test_weights_are_normalised_sparse_and_smooth(resolution):
    t = humanoid(resolution)
    w = t.weights
    assert np.all(w >= 0)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    assert (w > 0).sum(axis=1).max() <= 6
    assert (w.max(axis=1) == 1.0).mean() > 0.05  # many vertices bound to one bone exactly
    # Smooth: across any edge, the weights change by at most this much (L1), measured
    # 1.30 (small, edges up to 24 cm) and 0.58 (smpl).
    e = t.edges()
    jump = np.abs(w[e[:, 0]] - w[e[:, 1]]).sum(axis=1).max()
    assert jump < {"small": 1.5, "smpl": 0.8}[resolution]


def test_every_joint_moves_some_vertices():
    w = humanoid("small").weights
    assert np.all(w.max(axis=0) > 0.5)


def test_rest_pose_reproduces_template_exactly():
    t = humanoid("small")
    g = forward_kinematics(t.skeleton, np.tile(np.eye(3), (2, 22, 1, 1)))
    np.testing.assert_allclose(linear_blend_skinning(t.vertices, t.weights, g), t.vertices[None].repeat(2, 0),
                               atol=1e-12, rtol=0)


def test_fully_weighted_vertices_move_rigidly_with_their_bone():
    t = humanoid("small")
    rng = np.random.default_rng(3)
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_rotvec(rng.normal(0, 0.5, size=(2 * 22, 3))).as_matrix().reshape(2, 22, 3, 3)
    g = forward_kinematics(t.skeleton, rot, root_translation=np.array([[0.1, 0.2, 0.3], [0, 0, 0]]))
    posed = linear_blend_skinning(t.vertices, t.weights, g)
    checked = 0
    for j in range(22):
        idx = np.flatnonzero(t.weights[:, j] == 1.0)
        if len(idx) < 3:
            continue
        expected = t.vertices[idx] @ g[:, j, :3, :3].transpose(0, 2, 1) + g[:, j, None, :3, 3]
        np.testing.assert_allclose(posed[:, idx], expected, atol=1e-12)
        # and rigidly: pairwise distances are kept
        d0 = np.linalg.norm(t.vertices[idx, None] - t.vertices[None, idx], axis=-1)
        d1 = np.linalg.norm(posed[0][idx, None] - posed[0][None, idx], axis=-1)
        np.testing.assert_allclose(d1, d0, atol=1e-9)
        checked += 1
    assert checked >= 5


def test_template_build_is_deterministic_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("LART_MINI_CACHE", str(tmp_path))
    humanoid.cache_clear()  # the in-process memo: build from the (empty) disk cache
    a = humanoid("small")
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 2  # the small template and its weight reference
    humanoid.cache_clear()  # the in-process memo: build from the (empty) disk cache
    for f in files:  # rebuild from scratch, not from the cache
        f.unlink()
    b = humanoid("small")
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(a.weights, b.weights)


def test_primitives_are_owned_by_every_joint():
    owners = {p.owner for p in primitives(rest_skeleton())}
    assert owners == set(range(22))
