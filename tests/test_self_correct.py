"""Self-correction (lart_mini.pipeline.self_correct): exact rotations, a correction that
follows the target's vertex order, a model that is right about its target left alone, and
the same maths in `transfer`, `denoise`, `evaluate` and the CLI.

In float64 where two paths are compared, so that float rounding cannot hide a difference.
"""
import json
import math

import numpy as np
import torch
import trimesh

from data_gen import domain
from helpers import tiny_float64_inputs, tiny_wrapped_model
from lart_mini import denoise, transfer
from lart_mini.cli import main as cli
from lart_mini.network.losses import bbox_centre
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.mirror import MirrorAveraged
from lart_mini.pipeline.self_correct import AnchorFrames, SelfCorrected, kabsch, self_correct, self_error


def _rotation(angle, axis=(0.3, 1.0, -0.2)):
    """A rotation matrix (3, 3), float64 (Rodrigues)."""
    k = torch.tensor(axis, dtype=torch.float64)
    k = k / k.norm()
    K = torch.tensor([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]], dtype=torch.float64)
    return torch.eye(3, dtype=torch.float64) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _same(a, b):
    """Equal within a micrometre: `transfer`'s chunked decoding matches the model's forward up to
    rounding that this small untrained model's instance norms amplify to about 1e-8 m in float64."""
    return float((a - b).abs().max()) < 1e-6


def _body(n=600, seed=0):
    """(1, n, 3): points on an ellipsoid about 1.7 m tall, float64."""
    g = torch.Generator().manual_seed(seed)
    p = torch.randn(1, n, 3, generator=g, dtype=torch.float64)
    return p / p.norm(dim=-1, keepdim=True) * torch.tensor([0.25, 0.85, 0.15], dtype=torch.float64)


def test_kabsch_recovers_a_rotation_and_never_returns_a_reflection():
    g = torch.Generator().manual_seed(3)
    points = torch.randn(4, 20, 3, generator=g, dtype=torch.float64)
    R = torch.stack([_rotation(a) for a in (0.1, 1.0, 2.5, -3.0)])  # (4, 3, 3)
    moved = points @ R.transpose(-1, -2) + torch.randn(4, 1, 3, generator=g, dtype=torch.float64)
    assert torch.allclose(kabsch(points, moved), R, atol=1e-10)
    mirrored = points * torch.tensor([-1.0, 1.0, 1.0], dtype=torch.float64)  # best fit is a reflection
    fitted = kabsch(points, mirrored)
    assert torch.allclose(torch.linalg.det(fitted), torch.ones(4, dtype=torch.float64), atol=1e-10)
    assert torch.allclose(fitted @ fitted.transpose(-1, -2), torch.eye(3, dtype=torch.float64).expand(4, 3, 3), atol=1e-10)


def test_a_rigidly_turned_body_turns_every_vertex_vector_with_it():
    body = _body()
    R = _rotation(1.2)
    posed = (body @ R.T)[:, None]  # (1, 1, N, 3)
    vectors = torch.randn(1, body.shape[1], 3, dtype=torch.float64)
    turned = AnchorFrames(body, anchors=64, neighbours=8).rotate(posed, vectors)
    assert torch.allclose(turned[:, 0], vectors @ R.T, atol=1e-10)


def test_the_anchor_frames_follow_the_vertex_order():
    body = _body()
    posed = torch.stack([body[0] @ _rotation(0.7).T, body[0] * torch.tensor([1.0, 1.1, 0.9]).double()])[None]
    vectors = torch.randn(1, body.shape[1], 3, dtype=torch.float64)
    out = AnchorFrames(body, anchors=64, neighbours=8).rotate(posed, vectors)
    perm = torch.randperm(body.shape[1])
    shuffled = AnchorFrames(body[:, perm], anchors=64, neighbours=8).rotate(posed[:, :, perm], vectors[:, perm])
    assert torch.allclose(shuffled, out[:, :, perm], atol=1e-10)


def test_a_model_right_about_its_target_is_left_alone_and_a_biased_one_is_put_right():
    body = _body()
    bias = 0.003 * torch.randn_like(body)
    bias -= bias.mean(dim=1, keepdim=True)
    R = _rotation(math.pi / 2)  # a quarter turn: a bias subtracted unturned would be far off

    def copies_the_driving(driving, target):  # driven by itself, it returns the target exactly
        return driving

    moved = body[:, None].expand(1, 3, -1, -1) + 0.01 * torch.randn(1, 3, *body.shape[1:], dtype=torch.float64)
    assert torch.equal(self_correct(copies_the_driving, moved, body, alpha=1.0), moved)

    def biased(driving, target):  # the target plus a fixed bias, turned by R unless driven by itself
        turn = torch.eye(3, dtype=torch.float64) if torch.equal(driving[:, 0], target) else R
        return ((target + bias) @ turn.T)[:, None].expand(-1, driving.shape[1], -1, -1)

    truth = (body @ R.T)[:, None]
    driving = torch.zeros(1, 3, 10, 3, dtype=torch.float64)
    assert torch.allclose(self_error(biased, body, 3), bias, atol=1e-12)
    plain = (biased(driving, body) - truth).abs().max()
    corrected = (self_correct(biased, driving, body, alpha=1.0) - truth).abs().max()
    assert corrected < plain / 10, (float(corrected), float(plain))


@torch.no_grad()
def test_transfer_and_denoise_with_self_correct_are_the_wrapped_model():
    model = tiny_wrapped_model()
    longer, target = tiny_float64_inputs(frames=7)
    driving = longer[:, :3]  # one window: exactly the wrapped model on the centred inputs
    centred_d, centred_t = driving - bbox_centre(driving), target - bbox_centre(target)
    out = transfer(model, driving, target, self_correct=True)
    assert _same(out, SelfCorrected(model)(centred_d, centred_t))
    assert float((out - transfer(model, driving, target)).abs().max()) > 1e-3  # the correction does something
    both = transfer(model, driving, target, self_correct=True, mirror=True)
    assert _same(both, SelfCorrected(MirrorAveraged(model))(centred_d, centred_t))
    expected = self_correct(lambda d, t: transfer(model, d, t), longer - bbox_centre(longer), centred_t, frames=3)
    assert _same(transfer(model, longer, target, self_correct=True), expected)
    assert _same(denoise(model, longer[0], target[0], self_correct=True),
                 transfer(model, longer[0], target[0], self_correct=True))


def test_evaluate_with_self_correct_scores_the_corrected_model():
    model = tiny_wrapped_model().float()
    plain = evaluate(model, "seen", samples=2, batch_size=2)
    corrected = evaluate(model, "seen", samples=2, batch_size=2, self_correct=True)
    assert corrected["no_motion_pmd"] == plain["no_motion_pmd"] and corrected["pmd"] != plain["pmd"]


def test_cli_transfer_self_correct_writes_a_result(tmp_path):
    t = domain("human").template("small")
    trimesh.Trimesh(np.asarray(t.vertices), np.asarray(t.faces), process=False).export(tmp_path / "me.obj")
    assert cli(["transfer", "--motion", "wave", "--frames", "2", "--target", str(tmp_path / "me.obj"),
                "--out", str(tmp_path / "me.glb"), "--self-correct"]) == 0
    assert trimesh.load(tmp_path / "me.glb").metadata["frames"] == 2


def test_evaluate_bodies_and_the_cli_score_the_corrected_model(tmp_path):
    from lart_mini.pipeline.release import evaluate_bodies

    model = tiny_wrapped_model().float()
    plain = evaluate_bodies(model, samples=1, variants=("uniform_subdivision",))
    corrected = evaluate_bodies(model, samples=1, variants=("uniform_subdivision",), self_correct=True)
    for variant in ("original", "uniform_subdivision"):
        assert corrected[variant]["no_motion_pmd"] == plain[variant]["no_motion_pmd"]
        assert corrected[variant]["pmd"] != plain[variant]["pmd"]
    reports = {}
    for flags in ([], ["--self-correct"]):
        out = tmp_path / f"r{len(flags)}.json"
        assert cli(["evaluate", "--splits", "seen", "--samples", "2", "--json", str(out), *flags]) == 0
        reports[bool(flags)] = json.loads(out.read_text())
    assert reports[True]["self_correct"] and not reports[False]["self_correct"]
    # the shipped model gains on the first two seen samples (as on 101 of the 128 in benchmarks/self_correct.md)
    assert reports[True]["results"][0]["pmd"] < reports[False]["results"][0]["pmd"]
