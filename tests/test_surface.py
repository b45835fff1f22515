"""Surface metrics (face normals, normal error, edge distortion) and bootstrap intervals in evaluation."""
import math

import numpy as np
import pytest
import torch

from lart_mini import LART, LARTConfig
from lart_mini.pipeline.evaluation import bootstrap_ci, evaluate
from lart_mini.network.losses import pmd
from lart_mini.meshes.surface import edge_distortion, face_normals, normal_error_deg

from data_gen.variants import VARIANTS
from helpers import TINY

TRI = torch.tensor([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], dtype=torch.float64)
ONE_FACE = torch.tensor([[0, 1, 2]])


def _tiny_model():
    torch.manual_seed(0)
    model = LART(LARTConfig(**TINY))
    with torch.no_grad():  # gamma = 0 at init would hide the attention path
        model.attention.gamma.fill_(0.5)
    return model.eval()


def _random_mesh(n=12, f=20, seed=0):
    g = torch.Generator().manual_seed(seed)
    verts = torch.randn(n, 3, generator=g, dtype=torch.float64)
    faces = torch.stack([torch.randperm(n, generator=g)[:3] for _ in range(f)])  # distinct corners
    return verts, faces


def _rotation(seed=0):
    q, _ = torch.linalg.qr(torch.randn(3, 3, generator=torch.Generator().manual_seed(seed), dtype=torch.float64))
    return q * torch.sign(torch.linalg.det(q))  # det +1: a rotation, not a reflection


def test_face_normals_are_unit_and_follow_the_right_hand_rule():
    torch.testing.assert_close(face_normals(TRI, ONE_FACE), torch.tensor([[0.0, 0.0, 1.0]], dtype=torch.float64))
    flipped = face_normals(TRI, torch.tensor([[0, 2, 1]]))
    torch.testing.assert_close(flipped, torch.tensor([[0.0, 0.0, -1.0]], dtype=torch.float64))
    degenerate = face_normals(torch.zeros(3, 3), ONE_FACE)
    assert torch.isfinite(degenerate).all() and float(degenerate.abs().max()) == 0.0


def test_normal_error_is_zero_for_identical_meshes_and_90_for_a_quarter_turn():
    verts, faces = _random_mesh()
    assert abs(float(normal_error_deg(verts, verts, faces))) < 1e-12  # rounding only
    # a quarter turn about x sends (x, y, z) to (x, -z, y): the normal +z becomes -y
    quarter = torch.tensor([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    torch.testing.assert_close(face_normals(quarter, ONE_FACE), torch.tensor([[0.0, -1.0, 0.0]], dtype=torch.float64))
    assert abs(float(normal_error_deg(quarter, TRI, ONE_FACE)) - 90.0) < 1e-12
    # an eighth turn: 45 degrees; reversed orientation: 180 degrees
    eighth = torch.tensor([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], dtype=torch.float64)
    assert abs(float(normal_error_deg(eighth, TRI, ONE_FACE)) - 45.0) < 1e-12
    assert abs(float(normal_error_deg(TRI[[1, 0, 2]], TRI, ONE_FACE)) - 180.0) < 1e-12


def test_normal_error_is_invariant_to_a_common_rigid_motion_and_batches():
    verts, faces = _random_mesh()
    pred = verts + 0.1 * torch.randn(verts.shape, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    r, shift = _rotation(), torch.tensor([0.3, -2.0, 1.0], dtype=torch.float64)
    before = normal_error_deg(pred, verts, faces)
    assert float(before) > 0.5
    torch.testing.assert_close(normal_error_deg(pred @ r.T + shift, verts @ r.T + shift, faces), before)
    torch.testing.assert_close(edge_distortion(pred @ r.T + shift, verts @ r.T + shift, faces),
                               edge_distortion(pred, verts, faces))
    batch = normal_error_deg(torch.stack([pred, verts]), torch.stack([verts, verts]), faces)
    assert batch.shape == (2,)
    torch.testing.assert_close(batch, torch.stack([before, torch.zeros((), dtype=torch.float64)]))


@pytest.mark.parametrize("s", [2.0, 0.5, 0.25])  # powers of two scale lengths exactly
def test_edge_distortion_of_a_uniformly_scaled_mesh_is_exactly_s_minus_1(s):
    verts, faces = _random_mesh()
    assert float(edge_distortion(verts * s, verts, faces)) == abs(s - 1)
    assert float(edge_distortion(verts, verts, faces)) == 0.0


def test_edge_distortion_of_an_arbitrary_scale():
    verts, faces = _random_mesh()
    assert abs(float(edge_distortion(verts * 1.3, verts, faces)) - 0.3) < 1e-12


def test_edge_distortion_matches_a_python_loop_over_unique_edges():
    verts, faces = _random_mesh(n=10, f=15, seed=3)
    pred = verts + 0.2 * torch.randn(verts.shape, generator=torch.Generator().manual_seed(4), dtype=torch.float64)
    edges = set()
    for a, b, c in faces.tolist():
        for i, j in ((a, b), (b, c), (c, a)):
            edges.add((min(i, j), max(i, j)))
    assert len(edges) < 3 * len(faces)  # the mesh does share edges, so duplicates would count
    ratios = [abs(math.dist(pred[i].tolist(), pred[j].tolist()) / math.dist(verts[i].tolist(), verts[j].tolist()) - 1)
              for i, j in sorted(edges)]
    assert abs(float(edge_distortion(pred, verts, faces)) - sum(ratios) / len(ratios)) < 1e-12


def test_bad_shapes_raise_value_errors():
    verts, faces = _random_mesh()
    with pytest.raises(ValueError, match=r"pred must have shape \(\.\.\., N, 3\), got \(12, 2\)"):
        normal_error_deg(verts[:, :2], verts[:, :2], faces)
    with pytest.raises(ValueError, match="one shape"):
        edge_distortion(verts, verts[:-1], faces)
    with pytest.raises(ValueError, match=r"faces must have shape \(F, 3\)"):
        edge_distortion(verts, verts, faces[:, :2])
    with pytest.raises(ValueError, match="faces must index vertices"):
        normal_error_deg(verts, verts, faces + 12)
    with pytest.raises(ValueError, match="integer"):
        face_normals(verts, faces.double())
    with pytest.raises(ValueError, match=r"vertices must have shape"):
        face_normals(verts[0], faces)


def test_bootstrap_ci_contains_the_mean_narrows_with_samples_and_is_reproducible():
    rng = np.random.default_rng(1)
    small, large = rng.normal(5.0, 1.0, 20), rng.normal(5.0, 1.0, 2000)
    lo, hi = bootstrap_ci(small)
    assert lo < small.mean() < hi
    lo2, hi2 = bootstrap_ci(large)
    assert lo2 < large.mean() < hi2
    assert (hi2 - lo2) < (hi - lo) / 5  # width shrinks like 1 / sqrt(S): 10x here
    assert bootstrap_ci(small) == (lo, hi)  # fixed seed
    assert bootstrap_ci(small, level=0.5) != (lo, hi)
    assert bootstrap_ci([3.0]) == (3.0, 3.0)
    with pytest.raises(ValueError, match="shape"):
        bootstrap_ci(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="level"):
        bootstrap_ci(small, level=1.5)


def test_evaluate_reports_surface_metrics_and_a_pmd_interval():
    from data_gen import TripletConfig, make_triplet

    base = evaluate(None, "seen", samples=2)
    trips = [make_triplet(TripletConfig(split="seen", length=2), i) for i in range(2)]
    by_hand = []
    for t in trips:
        gt, faces = torch.tensor(t.ground_truth), torch.tensor(t.target_faces.astype(np.int64))
        still = torch.tensor(t.target)[None].expand_as(gt)
        by_hand.append((float(normal_error_deg(still, gt, faces).mean()), float(edge_distortion(still, gt, faces).mean())))
    assert base["no_motion_normal_error_deg"] == pytest.approx(np.mean([h[0] for h in by_hand]), rel=1e-4)
    assert base["no_motion_edge_distortion"] == pytest.approx(np.mean([h[1] for h in by_hand]), rel=1e-4)
    assert base["no_motion_normal_error_deg"] > 0.1 and base["no_motion_edge_distortion"] > 0  # the body moves
    assert "pmd" not in base and "pmd_ci95" not in base

    scored = evaluate(_tiny_model(), "seen", samples=2, batch_size=1)
    for key in ("pmd", "normal_error_deg", "edge_distortion", "no_motion_normal_error_deg", "no_motion_edge_distortion"):
        assert np.isfinite(scored[key]) and scored[key] > 0, key
    assert scored["no_motion_pmd"] == pytest.approx(base["no_motion_pmd"], rel=1e-6)
    assert 0 <= scored["normal_error_deg"] <= 180
    lo, hi = scored["pmd_ci95"]
    assert np.isfinite(lo) and np.isfinite(hi) and lo <= scored["pmd"] <= hi and lo < hi
    # the interval's end points are per-sample PMDs here: with S = 2 the 2.5% and 97.5%
    # quantiles of the resampled means are the smaller and the larger sample
    model = _tiny_model()
    per = []
    for t in trips:
        with torch.no_grad():
            pred = model(torch.tensor(t.driving, dtype=torch.float32)[None], torch.tensor(t.target, dtype=torch.float32)[None])
        per.append(float(pmd(pred[0], torch.tensor(t.ground_truth, dtype=torch.float32))))
    assert lo == pytest.approx(min(per), rel=1e-4) and hi == pytest.approx(max(per), rel=1e-4)


def test_evaluate_reports_each_family_and_bodies_that_are_not_the_template():
    from lart_mini.pipeline.release import evaluate_bodies, report

    scored = evaluate(_tiny_model(), "unseen", samples=4, batch_size=2)
    fams = scored["families"]
    assert sum(v["samples"] for v in fams.values()) == 4 and set(fams) <= {"kick", "bow", "jump"}
    # the split's mean is the sample-weighted mean of its families'
    assert scored["pmd"] == pytest.approx(sum(v["pmd"] * v["samples"] for v in fams.values()) / 4, rel=1e-6)
    # and of its targets at rest and posed, which split the same samples another way
    targets = scored["targets"]
    assert set(targets) <= {"target at rest", "target posed"} and sum(v["samples"] for v in targets.values()) == 4
    assert scored["pmd"] == pytest.approx(sum(v["pmd"] * v["samples"] for v in targets.values()) / 4, rel=1e-6)
    bodies = evaluate_bodies(None, samples=1, variants=("uniform_subdivision", "out_of_range"))
    # PMD on a uniformly subdivided body is taken on its original vertices: the same no-motion error
    assert bodies["uniform_subdivision"]["no_motion_pmd"] == pytest.approx(bodies["original"]["no_motion_pmd"], rel=1e-5)
    assert bodies["out_of_range"]["no_motion_pmd"] != pytest.approx(bodies["original"]["no_motion_pmd"], rel=1e-3)
    text = report({"results": [scored], "bodies": evaluate_bodies(_tiny_model(), samples=1, variants=("decimated",))})
    assert "| unseen | 4 |" in text and "| decimated | 1 |" in text
    assert any(f"| unseen: {name} | {v['samples']} |" in text for name, v in targets.items())


def test_the_release_reuses_seen_smpl_as_the_decimated_body_with_the_same_figures():
    from lart_mini.pipeline.release import evaluate_bodies, release_evaluation

    model = _tiny_model()
    released = release_evaluation(model, samples=1, body_samples=2, smpl_samples=2)
    assert list(released["bodies"]) == ["original", *VARIANTS]
    alone = evaluate_bodies(model, samples=2, variants=("decimated",))["decimated"]
    reused = released["bodies"]["decimated"]
    assert set(reused) == set(alone)
    for key, value in alone.items():
        assert reused[key] == pytest.approx(value, rel=1e-4), key
    # with another sample count the decimated body is scored on its own samples
    other = release_evaluation(model, samples=1, body_samples=1, smpl_samples=2)["bodies"]["decimated"]
    assert other["samples"] == 1 and reused["samples"] == 2
