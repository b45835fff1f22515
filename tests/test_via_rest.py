"""Transfer through the target at rest (lart_mini.pipeline.via_rest): the share follows how far
the model moved the target, a target the model leaves where it is gets the plain answer,
`transfer`, `evaluate` and the CLI compute the same blend, and on posed targets the shipped
model errs less this way.

In float64 where two paths are compared, so that float rounding cannot hide a difference.
"""
import numpy as np
import pytest
import torch
import trimesh

from helpers import tiny_float64_inputs, tiny_wrapped_model
from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini import load_pretrained, transfer
from lart_mini.cli import main as cli
from lart_mini.meshes.validate import InputError
from lart_mini.network.losses import centre, pmd
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.rigid import RigidRefiner
from lart_mini.pipeline.self_correct import SelfCorrected
from lart_mini.pipeline.via_rest import (ANSWER_ALPHA, RAMP, REST_DRIVER, REST_DRIVER_ALPHA, REST_DRIVER_SHARE, ROUNDS,
                                        SHARE, UNPOSE_ALPHA, at_rest, distance, rest_body,
                                        share, via_rest)


def _capsule(subdivisions=1):
    """(vertices (N, 3) float64, faces (F, 3)): an ellipsoid 0.5 x 1.7 x 0.3 m."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(sphere.vertices) * [0.25, 0.85, 0.15], np.asarray(sphere.faces)


def test_the_share_rises_from_zero_to_its_top_between_the_ramp_ends():
    lo, hi = RAMP
    d = torch.tensor([0.0, lo, (lo + hi) / 2, hi, 10 * hi])
    assert torch.allclose(share(d), torch.tensor([0.0, 0.0, SHARE / 2, SHARE, SHARE]))
    assert bool((share(torch.linspace(0, 2 * hi, 50)).diff() >= 0).all())
    assert float(share(d, top=0.0).abs().max()) == 0.0


def test_distance_is_relative_and_follows_vertex_order():
    g = torch.Generator().manual_seed(0)
    target = torch.randn(2, 40, 3, generator=g, dtype=torch.float64)
    moved = target + 0.1 * torch.randn(2, 40, 3, generator=g, dtype=torch.float64)
    d = distance(moved, target)
    assert d.shape == (2,) and bool((d > 0).all())
    assert torch.allclose(distance(target + 3.0, target), torch.zeros(2, dtype=torch.float64), atol=1e-12)
    assert torch.allclose(distance(7.0 * moved, 7.0 * target), d)  # dimensionless: any unit
    perm = torch.randperm(40, generator=g)
    assert torch.allclose(distance(moved[:, perm], target[:, perm]), d)


def test_a_target_the_model_leaves_at_rest_gets_the_plain_answer():
    v, f = _capsule()
    target = torch.from_numpy(v)[None]
    refiners = [RigidRefiner(target[0], f)]
    calls = []

    def run(driving, tg):  # answers every driving sequence with the target itself, shifted
        calls.append(tg)
        return tg[:, None].expand(-1, driving.shape[1], -1, -1) + 0.01 * driving.mean()

    driving = 0.2 * torch.randn(1, 3, 30, 3, dtype=torch.float64)
    out = via_rest(run, driving, target, refiners, rest_body().double())
    assert torch.equal(out, run(driving, target))
    # the answer, the unposing's rounds, and the answer again above: no second transfer
    assert len(calls) == 2 + ROUNDS
    assert torch.equal(via_rest(run, driving, target, refiners, rest_body().double(), top=0.0), run(driving, target))


def test_a_posed_target_gets_the_blend_of_the_two_answers():
    v, f = _capsule()
    target = torch.from_numpy(v)[None]
    refiners = [RigidRefiner(target[0], f)]
    bend = torch.from_numpy(v * [1.0, 1.0, 1.0] + [[0.0, 0.0, 0.3]] * (v[:, 1:2] > 0.3))[None]  # the top half moved

    def run(driving, tg):  # brings anything to `bend` when driven by the rest body, else moves it by 1 cm
        if driving.shape[2] == len(rest_body()):
            return bend[:, None].expand(-1, driving.shape[1], -1, -1)
        return tg[:, None].expand(-1, driving.shape[1], -1, -1) + 0.01

    driving = torch.zeros(1, 3, 30, 3, dtype=torch.float64)
    estimate = at_rest(run, target, refiners, rest_body().double(), 3)
    assert torch.allclose(estimate, refiners[0](bend))
    s = share(distance(estimate, target))
    assert float(s) == pytest.approx(SHARE)  # a clearly moved target: the full share
    out = via_rest(run, driving, target, refiners, rest_body().double())
    direct = run(driving, target)
    assert torch.allclose(out, direct + s * (run(driving, estimate) - direct))


def test_each_round_brings_the_last_estimate_to_rest_refined_onto_the_target():
    v, f = _capsule()
    target = torch.from_numpy(v)[None]
    refiners = [RigidRefiner(target[0], f)]

    def run(driving, tg):  # moves any body's top half half-way to 0.3 m along z: each round moves it again
        shift = torch.zeros_like(tg)
        shift[..., 2] = 0.5 * (0.3 - tg[..., 2]) * (tg[..., 1] > 0.3)
        return (tg + shift)[:, None].expand(-1, driving.shape[1], -1, -1)

    rest = rest_body().double()
    once = at_rest(run, target, refiners, rest, 3, rounds=1)
    twice = at_rest(run, target, refiners, rest, 3, rounds=2)
    assert torch.allclose(once, refiners[0](run(rest[None, None], target)[:, 0]))
    assert torch.allclose(twice, refiners[0](run(rest[None, None], once)[:, 0]))
    assert float(distance(twice, target)) > float(distance(once, target))  # the second round moved it further
    with pytest.raises(ValueError, match="rounds"):
        at_rest(run, target, refiners, rest, 3, rounds=0)


def test_transfer_via_rest_is_the_blend_of_the_self_corrected_unposing_and_needs_the_faces():
    model = tiny_wrapped_model()
    driving, _ = tiny_float64_inputs()
    v, f = _capsule()
    target = torch.from_numpy(v)[None].expand(2, -1, -1).contiguous()
    with pytest.raises(InputError, match="target_faces"):
        transfer(model, driving, target, via_rest=True)
    with pytest.raises(InputError, match="rest"):
        transfer(model, driving, target, via_rest=True, target_faces=f, rest=torch.zeros(5, 2))
    out = transfer(model, driving, target, via_rest=True, target_faces=f)
    centred, d = centre(target), centre(driving)
    refiners = [RigidRefiner(t, f) for t in centred]
    with torch.no_grad():
        expected = via_rest(model, d, centred, refiners, centre(rest_body().double()),
                            unpose=SelfCorrected(model, alpha=UNPOSE_ALPHA))
    assert float((out - expected).abs().max()) < 1e-6  # two runs of transfer agree to ~1e-8 m
    # self-corrected as well: the answers take ANSWER_ALPHA off, the unposer UNPOSE_ALPHA
    both = transfer(model, driving, target, self_correct=True, via_rest=True, target_faces=f)
    with torch.no_grad():
        expected = via_rest(SelfCorrected(model, alpha=ANSWER_ALPHA), d, centred, refiners,
                            centre(rest_body().double()), unpose=SelfCorrected(model, alpha=UNPOSE_ALPHA))
    assert float((both - expected).abs().max()) < 1e-6
    # the untrained model moves the capsule far from itself: the blend differs from the plain answer
    assert float((out - transfer(model, driving, target)).abs().max()) > 1e-4


def test_evaluate_and_the_cli_take_via_rest(tmp_path):
    model = tiny_wrapped_model().float()
    plain = evaluate(model, "seen", samples=2, batch_size=2)
    blended = evaluate(model, "seen", samples=2, batch_size=2, via_rest=True)
    assert blended["no_motion_pmd"] == plain["no_motion_pmd"]
    assert blended["pmd"] != plain["pmd"]
    v, f = _capsule(2)
    mesh = tmp_path / "body.obj"
    trimesh.Trimesh(v, f, process=False).export(mesh)
    out = tmp_path / "out"
    assert cli(["transfer", "--motion", "walk", "--frames", "3", "--target", str(mesh), "--out", str(out),
                "--via-rest"]) == 0
    frames = sorted(out.glob("frame_*.obj"))
    assert len(frames) == 3 and np.isfinite(trimesh.load(frames[0], process=False).vertices).all()


@torch.no_grad()
def test_the_shipped_model_errs_less_on_posed_targets_via_rest():
    # seed 2: neither the choice's samples (seed 1) nor the release evaluation's (seed 0)
    model = load_pretrained()
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=24, seed=2))
    posed = [TripletDataset.tensors(t) for t in map(ds.triplet, range(24)) if not t.info["target_at_rest"]][:6]
    assert len(posed) == 6
    plain, blended = [], []
    for t in posed:
        plain.append(float(pmd(transfer(model, t["driving"], t["target"]), t["ground_truth"])))
        blended.append(float(pmd(transfer(model, t["driving"], t["target"], via_rest=True,
                                          target_faces=t["target_faces"]), t["ground_truth"])))
    assert np.mean(blended) < 0.9 * np.mean(plain)


def test_the_driving_frames_are_encoded_once_for_both_targets(monkeypatch):
    model = tiny_wrapped_model()
    driving, _ = tiny_float64_inputs()
    v, f = _capsule()
    target = torch.from_numpy(v)[None].expand(2, -1, -1).contiguous()
    encoded = []
    encode = model.encode_frames
    monkeypatch.setattr(model, "encode_frames", lambda frames, *args: encoded.append(frames) or encode(frames, *args))
    out = transfer(model, driving, target, via_rest=True, target_faces=f)
    # the driving sequence, the rest body (once, for every round of the unposing) and, in each
    # round, the body being unposed driven by itself (its self-correction): the driving
    # sequence is not encoded again for the estimate at rest
    assert len(encoded) == 2 + ROUNDS
    assert float((out - transfer(model, driving, target)).abs().max()) > 1e-4  # the blend did run


def test_evaluate_through_transfer_windows_scores_the_same_answer():
    # window=3 on 3-frame samples goes through `transfer` (its own refiner, built once); the
    # default path calls the model on the whole batch: the same answer up to float rounding
    model = tiny_wrapped_model().float()
    how = {"samples": 2, "batch_size": 2, "self_correct": True, "via_rest": True, "rigid": True}
    whole = evaluate(model, "seen", **how)
    windowed = evaluate(model, "seen", window=3, **how)
    assert windowed["pmd"] == pytest.approx(whole["pmd"], rel=1e-4)
    assert windowed["normal_error_deg"] == pytest.approx(whole["normal_error_deg"], rel=1e-3)
    assert whole["pmd"] != evaluate(model, "seen", samples=2, batch_size=2, window=3)["pmd"]


def _other_model():
    """A second tiny float64 model with other weights: a rest driver that is not the unposing model."""
    torch.manual_seed(5)
    other = tiny_wrapped_model()
    with torch.no_grad():
        for p in other.parameters():
            p.add_(0.05 * torch.randn_like(p))
    return other


def test_a_rest_driver_gives_both_answers_while_the_model_brings_the_target_to_rest():
    model, driver = tiny_wrapped_model(), _other_model()
    driving, _ = tiny_float64_inputs()
    v, f = _capsule()
    target = torch.from_numpy(v)[None].expand(2, -1, -1).contiguous()
    with pytest.raises(InputError, match="via_rest"):
        transfer(model, driving, target, rest_driver=driver)
    centred, d = centre(target), centre(driving)
    refiners = [RigidRefiner(t, f) for t in centred]
    for self_correct in (False, True):
        out = transfer(model, driving, target, self_correct=self_correct, via_rest=True, target_faces=f,
                       rest_driver=driver)
        with torch.no_grad():
            expected = via_rest(SelfCorrected(driver, alpha=REST_DRIVER_ALPHA if self_correct else 0.0), d, centred,
                                refiners, centre(rest_body().double()), unpose=SelfCorrected(model, alpha=UNPOSE_ALPHA),
                                top=REST_DRIVER_SHARE)
        assert float((out - expected).abs().max()) < 1e-6
        itself = transfer(model, driving, target, self_correct=self_correct, via_rest=True, target_faces=f)
        assert float((out - itself).abs().max()) > 1e-4  # the driver's answers, not the model's
    # evaluate takes it the same way, on the whole batch and through transfer's windows
    how = {"samples": 2, "batch_size": 2, "self_correct": True, "via_rest": True, "rigid": True}
    small, other = tiny_wrapped_model().float(), _other_model().float()
    driven = evaluate(small, "seen", rest_driver=other, **how)
    assert driven["pmd"] != evaluate(small, "seen", **how)["pmd"]
    assert driven["pmd"] == pytest.approx(evaluate(small, "seen", window=3, rest_driver=other, **how)["pmd"], rel=1e-4)


@torch.no_grad()
def test_the_shipped_rest_driver_errs_less_than_the_model_via_rest():
    # seed 2: neither the choice's samples (seed 1) nor the release evaluation's (seed 0)
    model, driver = load_pretrained(), load_pretrained(REST_DRIVER)
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=8, seed=2))
    itself, driven = [], []
    for t in map(TripletDataset.tensors, map(ds.triplet, range(8))):
        how = {"via_rest": True, "rigid": True, "target_faces": t["target_faces"]}
        itself.append(float(pmd(transfer(model, t["driving"], t["target"], self_correct=True, **how), t["ground_truth"])))
        driven.append(float(pmd(transfer(model, t["driving"], t["target"], rest_driver=driver, **how), t["ground_truth"])))
    assert np.mean(driven) < np.mean(itself)


def test_the_cli_takes_the_shipped_rest_driver_with_the_shipped_model_only():
    from lart_mini.commands.use import rest_driver_for

    driver, name = rest_driver_for("auto", "human", True, True)
    assert driver is not None and name == REST_DRIVER
    assert rest_driver_for("auto", "human", True, False) == (None, None)  # your own --checkpoint answers itself
    assert rest_driver_for("self", "human", True, True) == (None, None)
    assert rest_driver_for("auto", "hand", True, True) == (None, None)  # the human's driver only
    assert rest_driver_for("auto", "human", False, True) == (None, None)  # only with --via-rest
    assert rest_driver_for(REST_DRIVER, "human", True, False)[0] is not None  # named: taken with any model
