"""Driving correction (lart_mini.pipeline.drive_correct): the error is the driving sequence minus the
answer onto the driving body, a perfect answer changes nothing, `transfer`, `evaluate` and the CLI
feed the same corrected sequence, and with the shipped models the correction errs less.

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
from lart_mini.pipeline.drive_correct import BETA, drive_corrected, drive_error
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.via_rest import REST_DRIVER


def _sequence(seed=0):
    """(B=2, T=4, N1=30, 3) float64, each frame centred: a body whose points move over time."""
    g = torch.Generator().manual_seed(seed)
    first = 0.3 * torch.randn(2, 1, 30, 3, generator=g, dtype=torch.float64)
    motion = 0.05 * torch.randn(2, 4, 30, 3, generator=g, dtype=torch.float64).cumsum(dim=1)
    return centre(first + motion - motion[:, :1])


def test_a_perfect_answer_leaves_the_driving_sequence_as_it_is():
    driving = _sequence()
    seen = []

    def perfect(d, target, refiners):  # gives the driving sequence back, shifted: PMD sees no shift
        seen.append(target)
        return d + 0.2
    assert float(drive_error(perfect, driving).abs().max()) < 1e-12
    assert torch.equal(seen[0], driving[:, 0])  # the driving body is the target: its first frame
    assert float((drive_corrected(perfect, driving) - driving).abs().max()) < 1e-12


def test_a_model_that_does_half_the_motion_is_fed_more_of_it():
    driving = _sequence(1)

    def half(d, target, refiners):  # moves the target half way along each frame's motion
        return target[:, None] + 0.5 * (d - d[:, :1])
    error = drive_error(half, driving)
    assert torch.allclose(error, driving - centre(driving[:, :1] + 0.5 * (driving - driving[:, :1])), atol=1e-12)
    assert torch.allclose(drive_corrected(half, driving, beta=0.4), centre(driving + 0.4 * error), atol=1e-12)
    # fed the corrected sequence, the same model does more of the motion than before
    before = (half(driving, driving[:, 0], None) - driving).square().mean()
    after = (half(drive_corrected(half, driving, beta=1.0), driving[:, 0], None) - driving).square().mean()
    assert float(after) < float(before)


def test_beta_zero_runs_nothing():
    driving = _sequence()

    def refuse(*_):
        raise AssertionError("the answer was computed")
    assert drive_corrected(refuse, driving, beta=0) is driving


def test_transfer_feeds_the_corrected_sequence_and_needs_the_driving_faces():
    model = tiny_wrapped_model()
    driving, target = tiny_float64_inputs()
    out = transfer(model, driving, target, drive_correct=True)
    d = centre(driving)
    with torch.no_grad():
        expected = transfer(model, d + BETA * drive_error(lambda dr, tg, _: transfer(model, dr, tg), d), target)
    assert float((out - expected).abs().max()) < 1e-6  # transfer of shifted inputs agrees to ~1e-8 m
    assert float((out - transfer(model, driving, target)).abs().max()) > 1e-4  # it did change the answer
    sphere = trimesh.creation.icosphere(subdivisions=1)
    with pytest.raises(InputError, match="driving_faces"):
        transfer(model, driving, target[:, :len(sphere.vertices)], rigid=True, target_faces=sphere.faces[:10],
                 drive_correct=True)


def test_evaluate_and_the_cli_take_drive_correct(tmp_path):
    model = tiny_wrapped_model().float()
    how = {"samples": 2, "batch_size": 2, "via_rest": True, "rigid": True}
    plain = evaluate(model, "seen", **how)
    corrected = evaluate(model, "seen", drive_correct=True, **how)
    assert corrected["no_motion_pmd"] == plain["no_motion_pmd"]
    assert corrected["pmd"] != plain["pmd"]
    # through transfer's windows (one sample at a time) it is the same answer up to float rounding
    assert evaluate(model, "seen", window=3, drive_correct=True, **how)["pmd"] == pytest.approx(corrected["pmd"], rel=1e-4)
    sphere = trimesh.creation.icosphere(subdivisions=2)
    mesh = tmp_path / "body.obj"
    trimesh.Trimesh(np.asarray(sphere.vertices) * [0.25, 0.85, 0.15], sphere.faces, process=False).export(mesh)
    out = tmp_path / "out"
    assert cli(["transfer", "--motion", "walk", "--frames", "3", "--target", str(mesh), "--out", str(out),
                "--rigid", "--drive-correct"]) == 0
    frames = sorted(out.glob("frame_*.obj"))
    assert len(frames) == 3 and np.isfinite(trimesh.load(frames[0], process=False).vertices).all()


@torch.no_grad()
def test_the_shipped_models_err_less_on_unseen_motions_fed_the_corrected_motion_and_less_again_mirrored():
    # seed 2: neither the choices' samples (seed 1) nor the release evaluation's (seed 0). The
    # unseen split, where the release evaluation's gain is large (11.34 -> 8.27 x 1e-4, better on
    # 114 of 128); on seen samples it is small (4.03 -> 3.79) and 8 of them do not show it (seed 2's
    # first 8: 8.47 -> 8.52, one sample at 47 x 1e-4 decides their mean). Mirror averaging on top
    # (the package's best, benchmarks/mirror_best.md: unseen 8.27 -> 7.02, better on 93 of 128).
    model, driver = load_pretrained(), load_pretrained(REST_DRIVER)
    ds = TripletDataset(TripletConfig(split="unseen", frames=3, length=8, seed=2))
    before, after, mirrored = [], [], []
    for t in map(TripletDataset.tensors, map(ds.triplet, range(8))):
        how = {"self_correct": True, "via_rest": True, "rigid": True, "target_faces": t["target_faces"],
               "rest_driver": driver}
        before.append(float(pmd(transfer(model, t["driving"], t["target"], **how), t["ground_truth"])))
        how.update(drive_correct=True, driving_faces=t["driving_faces"])
        after.append(float(pmd(transfer(model, t["driving"], t["target"], **how), t["ground_truth"])))
        mirrored.append(float(pmd(transfer(model, t["driving"], t["target"], mirror=True, **how), t["ground_truth"])))
    assert np.mean(after) < 0.9 * np.mean(before)  # 11.39 -> 9.08 when written
    assert np.mean(mirrored) < np.mean(after)  # 9.08 -> 8.49 when written
