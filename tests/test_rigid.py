"""The rigid refinement (lart_mini.pipeline.rigid): a rigidly moved target is left as it is,
noise on one is mostly taken off, the result follows the vertex order and translations, and
`transfer`, `evaluate` and the CLI apply the same maths.

In float64 where two paths are compared, so that float rounding cannot hide a difference.
"""
import math

import numpy as np
import pytest
import torch
import trimesh

from helpers import tiny_float64_inputs, tiny_wrapped_model
from lart_mini import transfer
from lart_mini.cli import main as cli
from lart_mini.meshes.validate import InputError
from lart_mini.network.losses import centre
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.network.density import vertex_areas
from lart_mini.pipeline.rigid import RigidRefiner, cotangent_weights, nearest_rotations, patches, refine


def _rotation(angle, axis=(0.3, 1.0, -0.2)):
    """A rotation matrix (3, 3), float64 (Rodrigues)."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _capsule(subdivisions=3):
    """(vertices (N, 3) float64, faces (F, 3)): an ellipsoid 0.5 x 1.7 x 0.3 m."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(sphere.vertices) * [0.25, 0.85, 0.15], np.asarray(sphere.faces)


def test_nearest_rotations_recover_a_rotation_and_never_a_reflection():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((4, 20, 3))
    R = np.stack([_rotation(t) for t in (0.1, 1.0, 2.5, -3.0)])
    b = a @ np.swapaxes(R, -1, -2)  # b_k = R a_k
    assert np.allclose(nearest_rotations(np.swapaxes(a, -1, -2) @ b), R, atol=1e-10)
    mirrored = a * [-1.0, 1.0, 1.0]  # the best fit is a reflection
    fitted = nearest_rotations(np.swapaxes(a, -1, -2) @ mirrored)
    assert np.allclose(np.linalg.det(fitted), 1.0, atol=1e-10)


def test_the_energy_weights_are_the_surface_integrals():
    v, f = _capsule()
    w = cotangent_weights(v, f)
    assert (w != w.T).nnz == 0 and w.data.min() >= 0
    # the cotangent Laplacian of a linear function vanishes at an interior vertex of a flat mesh
    grid = trimesh.creation.box().subdivide().subdivide()  # flat faces: each side of the box is a plane
    gv, gf = np.asarray(grid.vertices), np.asarray(grid.faces)
    gw = cotangent_weights(gv, gf)
    lap = np.asarray(gw.sum(axis=1)).ravel()[:, None] * gv - gw @ gv  # (N, 3)
    centre_of_face = np.flatnonzero(np.isclose(np.abs(gv).max(1), 0.5) & (np.sort(np.abs(gv), axis=1)[:, 1] < 0.3))
    assert centre_of_face.size and np.abs(lap[centre_of_face]).max() < 1e-12
    # the pull is weight x each vertex's share of the surface: it sums to the weight
    assert np.isclose(RigidRefiner(v, f, weight=50.0)._pull.sum(), 50.0)


def _alternating(answer, v, f, weight, iterations, anchors):
    """The refinement written out: each round, every patch's covariance summed edge by edge,
    its rotation, then the positions solved for: (T, N, 3) -> (T, N, 3)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spl

    owner = patches(v, f, anchors)
    w = cotangent_weights(v, f).tocoo()
    i, j, wij = w.row, w.col, w.data
    e = v[i] - v[j]
    area = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)  # (F,)
    pull = weight * np.bincount(f.ravel(), np.repeat(area / 3, 3), minlength=len(v)) / area.sum()
    matrix = sp.diags(np.asarray(w.sum(axis=1)).ravel()) - w + sp.diags(pull)
    out = []
    for p in answer:
        x = p
        for _ in range(iterations + 1):  # the last round's rotations give the answer's positions
            cov = np.zeros((owner.max() + 1, 3, 3))
            np.add.at(cov, owner[i], wij[:, None, None] * e[:, :, None] * (x[i] - x[j])[:, None, :])
            r = nearest_rotations(cov)[owner]  # (N, 3, 3)
            rhs = np.zeros_like(p)
            np.add.at(rhs, i, 0.5 * wij[:, None] * ((r[i] + r[j]) @ e[:, :, None])[..., 0])
            x = spl.spsolve(matrix.tocsc(), rhs + pull[:, None] * p)
        out.append(x)
    return np.stack(out)


def test_the_rounds_on_the_patch_rotations_are_the_alternating_minimisation():
    v, f = _capsule(2)
    rng = np.random.default_rng(4)
    answer = np.stack([v @ _rotation(a).T + 0.03 * rng.standard_normal(v.shape) for a in (0.3, 2.0)])
    for iterations, anchors in ((1, 40), (6, 40), (6, len(v))):
        expected = _alternating(answer, v, f, 50.0, iterations, anchors)
        got = refine(torch.from_numpy(answer), v, f, weight=50.0, iterations=iterations, anchors=anchors).numpy()
        assert np.abs(got - expected).max() < 1e-9
        # Two frames: each round solved directly, the rounds' map not made; then through the map.
        refiner = RigidRefiner(v, f, 50.0, iterations, anchors)
        assert np.abs(refiner(torch.from_numpy(answer)).numpy() - expected).max() < 1e-9
        assert refiner._map is None
        refiner._rounds_map()
        assert np.abs(refiner(torch.from_numpy(answer)).numpy() - expected).max() < 1e-9
    # Many frames make the map: 6 rounds x 8 frames solve for more columns than 40 patches' map.
    many = RigidRefiner(v, f, 50.0, 6, 40)
    many(torch.from_numpy(np.concatenate([answer] * 4)))
    assert many._map is not None


def test_patches_follow_the_surface_not_space():
    # two spheres 1 mm apart: no patch may hold vertices of both
    a, f = _capsule(2)
    b = a + [0.5 + 0.001, 0.0, 0.0]
    v, faces = np.concatenate([a, b]), np.concatenate([f, f + len(a)])
    owner = patches(v, faces, 64)
    assert not set(owner[:len(a)]) & set(owner[len(a):])
    assert len(set(owner)) == 64


def test_a_rigidly_moved_target_is_left_as_it_is():
    v, f = _capsule()
    moved = v @ _rotation(1.3).T + [0.2, -0.1, 0.4]
    for answer in (moved, np.stack([moved, v])):
        out = refine(torch.from_numpy(answer), v, f)
        assert out.dtype == torch.float64 and out.shape == answer.shape
        assert float((out - torch.from_numpy(answer)).abs().max()) < 1e-9


def test_noise_on_a_moved_target_is_mostly_taken_off_and_its_mean_kept():
    v, f = _capsule()
    rng = np.random.default_rng(1)
    clean = v @ _rotation(0.7).T
    noisy = clean + 0.01 * rng.standard_normal(v.shape)
    out = refine(torch.from_numpy(noisy), v, f).numpy()
    assert np.sqrt(((out - clean) ** 2).mean()) < 0.3 * np.sqrt(((noisy - clean) ** 2).mean())
    # the pull is area weighted: the area-weighted mean position does not drift
    m = vertex_areas(torch.from_numpy(v), torch.from_numpy(f)).numpy()  # (N, 1)
    assert np.abs((m * (out - noisy)).sum(0) / m.sum()).max() < 1e-3


def test_the_refinement_follows_vertex_order_translation_and_scale():
    v, f = _capsule(2)
    rng = np.random.default_rng(2)
    answer = torch.from_numpy(v @ _rotation(0.4).T + 0.02 * rng.standard_normal(v.shape))
    out = refine(answer, v, f)
    perm = rng.permutation(len(v))
    inverse = np.argsort(perm)
    shuffled = refine(answer[perm], v[perm], inverse[f])
    assert float((shuffled - out[perm]).abs().max()) < 1e-10
    shift = torch.tensor([0.3, -0.2, 0.1], dtype=torch.float64)
    assert float((refine(answer + shift, v, f) - (out + shift)).abs().max()) < 1e-10
    # a hand-sized copy (or the body in centimetres) gets the same answer, scaled
    for s in (0.1, 100.0):
        assert float((refine(s * answer, s * v, f) - s * out).abs().max()) < 1e-9 * s


def test_a_vertex_in_no_face_stays_at_the_answer_and_zero_iterations_change_nothing():
    v, f = _capsule(2)
    v = np.concatenate([v, [[0.0, 1.2, 0.0]]])  # one more vertex, in no face
    answer = torch.from_numpy(v + 0.01)
    out = refine(answer, v, f)
    assert torch.allclose(out[-1], answer[-1], atol=1e-9)
    assert torch.equal(refine(answer, v, f, iterations=0), answer)


def test_bad_inputs_get_clear_errors():
    v, f = _capsule(1)
    with pytest.raises(InputError, match="target faces"):
        RigidRefiner(v, f + len(v))
    with pytest.raises(InputError, match="weight"):
        RigidRefiner(v, f, weight=0.0)
    with pytest.raises(InputError, match="shape"):
        RigidRefiner(v, f)(torch.zeros(2, len(v) + 1, 3))


def test_transfer_refines_the_centred_answer_and_needs_the_faces():
    model = tiny_wrapped_model()
    driving, _ = tiny_float64_inputs()
    v, f = _capsule(1)
    target = torch.from_numpy(v)[None].expand(2, -1, -1).contiguous()
    with pytest.raises(InputError, match="target_faces"):
        transfer(model, driving, target, rigid=True)
    with pytest.raises(InputError, match="target_faces"):
        transfer(model, driving, target, rigid=True, target_faces=f[:, :2])
    plain = transfer(model, driving, target)
    out = transfer(model, driving, target, rigid=True, target_faces=torch.from_numpy(f))
    centred = centre(target)
    for b in range(2):  # within a micrometre: two runs of transfer agree to ~1e-8 m (the tiny model's norms)
        assert float((out[b] - RigidRefiner(centred[b], f)(plain[b])).abs().max()) < 1e-6
    assert float((out - plain).abs().max()) > 1e-4  # the untrained model's answer is far from rigid


def test_evaluate_scores_the_refined_answer():
    model = tiny_wrapped_model().float()
    plain = evaluate(model, "seen", samples=2, batch_size=2)
    refined = evaluate(model, "seen", samples=2, batch_size=2, rigid=True)
    assert refined["no_motion_pmd"] == plain["no_motion_pmd"]
    assert refined["pmd"] != plain["pmd"]
    # a rigid answer has the target's edge lengths: less distortion than the untrained model's
    assert refined["edge_distortion"] < plain["edge_distortion"]


def test_cli_transfer_rigid_writes_a_smoother_result(tmp_path):
    v, f = _capsule(2)
    mesh = tmp_path / "body.obj"
    trimesh.Trimesh(v * [1.0, 1.0, 1.0], f, process=False).export(mesh)
    outs = {}
    for flag in ([], ["--rigid"]):
        out = tmp_path / f"out{len(flag)}"
        assert cli(["transfer", "--motion", "walk", "--frames", "3", "--target", str(mesh), "--out", str(out), *flag]) == 0
        outs[bool(flag)] = np.stack([trimesh.load(p, process=False).vertices for p in sorted(out.glob("frame_*.obj"))])
    rest = np.linalg.norm(v[f[:, 0]] - v[f[:, 1]], axis=-1)
    stretch = {k: np.abs(np.linalg.norm(x[:, f[:, 0]] - x[:, f[:, 1]], axis=-1) / rest - 1).mean() for k, x in outs.items()}
    assert stretch[True] < stretch[False]
