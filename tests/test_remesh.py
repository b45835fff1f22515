"""Remeshing (data_gen.remesh) and variant bodies (data_gen.variants): exact ground truth, clean meshes."""
import numpy as np
import pytest
import trimesh

from data_gen import TripletConfig, humanoid, make_triplet
from data_gen.variants import VARIANTS, variant_triplet
from data_gen.remesh import densify_target, subdivide


@pytest.fixture(scope="module")
def small():
    return humanoid("small")


def _mesh(v, f):
    return trimesh.Trimesh(v, f, process=False)


def test_local_subdivision_keeps_originals_adds_midpoints_and_stays_a_clean_surface(small):
    mask = np.random.default_rng(0).uniform(size=len(small.faces)) < 0.1
    frames = small.vertices[None] + np.random.default_rng(1).normal(0, 0.01, (3, small.num_vertices, 3))  # (T, N, 3)
    v, f, parents = subdivide(frames, small.faces, mask)
    n = small.num_vertices
    assert v.shape == (3, n + len(parents), 3) and f.min() >= 0 and f.max() < v.shape[1]
    np.testing.assert_array_equal(v[:, :n], frames)
    np.testing.assert_allclose(v[:, n:], (frames[:, parents[:, 0]] + frames[:, parents[:, 1]]) / 2, atol=0)
    before, after = _mesh(frames[0], small.faces), _mesh(v[0], f)
    assert before.is_watertight and before.is_winding_consistent
    assert after.is_watertight and after.is_winding_consistent
    assert after.area == pytest.approx(before.area, rel=1e-12)
    assert after.volume == pytest.approx(before.volume, rel=1e-12)  # same outward winding
    assert len(f) > len(small.faces) + 3 * mask.sum()  # green closure split some neighbours too


def test_uniform_subdivision_gives_4f_faces(small):
    v, f, parents = subdivide(small.vertices, small.faces, np.ones(len(small.faces), bool))
    assert f.shape == (4 * len(small.faces), 3)
    assert len(parents) == len(small.edges())  # one midpoint per edge
    assert _mesh(v, f).is_watertight and _mesh(v, f).is_winding_consistent


def test_densify_target_applies_masks_in_sequence(small):
    mask = np.zeros(len(small.faces), bool)
    mask[:50] = True
    gt = np.stack([small.vertices, small.vertices * 1.1])
    target, gt2, faces, n = densify_target(small.vertices, gt, small.faces, [mask, mask])
    assert n == small.num_vertices and target.shape[0] == gt2.shape[1] and faces.max() < len(target)
    np.testing.assert_allclose(gt2[1], target * 1.1, atol=1e-12)  # the same linear operation on both
    once = densify_target(small.vertices, gt, small.faces, [mask])[0]
    assert len(target) > len(once) > n
    assert _mesh(target, faces).is_watertight and _mesh(target, faces).is_winding_consistent


def test_subdivided_extremities_ground_truth_is_the_samples_own():
    cfg = TripletConfig(frames=2)
    base, trip = make_triplet(cfg, 1), variant_triplet(cfg, 1, "subdivided_extremities")
    n = trip.info["n_original"]
    assert n == 1200 and trip.target.shape[0] > n
    np.testing.assert_array_equal(trip.ground_truth[:, :n], base.ground_truth)
    np.testing.assert_array_equal(trip.target[:n], base.target)
    np.testing.assert_array_equal(trip.driving, base.driving)
    mesh = _mesh(trip.target, trip.target_faces)
    assert mesh.is_watertight and mesh.is_winding_consistent


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_is_a_real_motion_of_a_clean_shuffled_body(variant):
    trip = variant_triplet(TripletConfig(frames=2), 0, variant)
    assert trip.ground_truth.shape[1:] == trip.target.shape
    assert np.abs(trip.ground_truth[0] - trip.target).max() > 0.05
    assert not np.array_equal(trip.target_perm, np.arange(len(trip.target_perm)))
    assert _mesh(trip.target, trip.target_faces).is_watertight


def test_out_of_range_shape_is_outside_the_training_truncation():
    from data_gen import DISTRIBUTION
    from data_gen.shapes import TRUNCATION

    shape = variant_triplet(TripletConfig(frames=1), 2, "out_of_range").info["target_shape"]
    z = {k: (shape[k] - mean) / sd for k, (mean, sd) in DISTRIBUTION.items() if k != "belly"}
    assert all(TRUNCATION < 3.0 <= abs(v) <= 3.5 for v in z.values()), z
