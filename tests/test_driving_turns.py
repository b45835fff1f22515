"""The driving body's turns (lart_mini.pipeline.driving_turns): a body turned as the driving one
comes back exactly, a noisy answer is mended, the driving body's vertex order is free, and
`transfer`, `evaluate` and the CLI apply the same maths with clear errors."""
import numpy as np
import pytest
import torch
import trimesh

from data_gen.dataset import TripletConfig, TripletDataset, driving_rest, make_triplet
from helpers import tiny_wrapped_model
from lart_mini import transfer
from lart_mini.cli import main as cli
from lart_mini.meshes.surface import normal_error_deg
from lart_mini.meshes.validate import InputError
from lart_mini.network.losses import centre, pmd
from lart_mini.pipeline.driving_turns import DrivingTurns, partway
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.release import evaluate_bodies
from lart_mini.pipeline.twist import rotations


def _tube():
    """(vertices (N, 3), faces): a closed tube 0.6 m long along y, 4 cm in radius, its vertices
    moved by 0.1 mm at random (no exact distance ties for the farthest-point anchors)."""
    tube = trimesh.creation.cylinder(radius=0.04, height=0.6, sections=24)
    v, f = trimesh.remesh.subdivide_to_size(tube.vertices, tube.faces, 0.03)
    v = np.asarray(v)[:, [0, 2, 1]]
    v = v + 1e-4 * np.random.default_rng(5).standard_normal(v.shape)
    return v, np.asarray(f)


def _turn(v, angle, axis=(0.3, 1.0, 0.2)):
    axis = np.asarray(axis) / np.linalg.norm(axis)
    return v @ rotations(axis, np.array(angle)).T


def _angle(before, after):
    """Radians: the best rotation's angle turning `before` (N, 3) onto `after` (Kabsch)."""
    u, _, vt = np.linalg.svd((before - before.mean(0)).T @ (after - after.mean(0)))
    r = vt.T @ u.T
    return float(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))


def test_a_body_turned_as_the_driving_one_comes_back_exactly():
    v, f = _tube()
    perm = np.random.default_rng(1).permutation(len(v))  # the driving body's own vertex order
    frames = [_turn(v, a) + [0.1 * a, 0.0, 0.0] for a in (0.0, 0.5, 1.2)]
    driving = torch.from_numpy(np.stack(frames)[:, perm])  # (T, N1, 3)
    truth = torch.from_numpy(np.stack([_turn(v, a) + [0.0, 0.3, -0.1] for a in (0.0, 0.5, 1.2)]))
    turns = DrivingTurns(v, f, v[perm])
    assert float((turns(truth, driving) - truth).abs().max()) < 1e-9  # the answer right: nothing moves
    noisy = truth + 0.004 * torch.randn(truth.shape, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    out = turns(noisy, driving)
    assert out.shape == noisy.shape and out.dtype == torch.float64
    # the turns are the driving body's exactly; only the pull towards the noisy positions is left
    assert float(pmd(out, truth)) < 0.25 * float(pmd(noisy, truth))
    ft = torch.from_numpy(f)
    assert float(normal_error_deg(out, truth, ft).mean()) < 0.2 * float(normal_error_deg(noisy, truth, ft).mean())


def test_the_driving_body_s_vertex_order_is_free_and_share_zero_keeps_the_answer_s_turns():
    v, f = _tube()
    rng = np.random.default_rng(2)
    driving = torch.from_numpy(np.stack([_turn(v, 0.7)]))
    answer = torch.from_numpy(np.stack([_turn(v, 0.4) + 0.002 * rng.standard_normal(v.shape)]))
    out = DrivingTurns(v, f, v)(answer, driving)
    perm = rng.permutation(len(v))
    assert float((DrivingTurns(v, f, v[perm])(answer, driving[:, perm]) - out).abs().max()) < 1e-12
    # the tube's turn as a whole: the answer's own (0.4 rad) with share 0, towards the driving
    # body's (0.7) as the share grows, held back by the pull towards the answer's positions
    turned = [_angle(v, DrivingTurns(v, f, v, share=s)(answer, driving)[0].numpy()) for s in (0.0, 0.5)]
    assert abs(turned[0] - 0.4) < 0.005 and turned[0] + 0.05 < turned[1] < _angle(v, out[0].numpy()) - 0.05
    z = np.array([0.0, 0.0, 1.0])
    half = partway(np.eye(3)[None], rotations(z, np.array([1.0]))[None] @ np.eye(3), 0.5)
    assert np.allclose(half, rotations(z, np.array([0.5])), atol=1e-12)


def test_the_driving_body_s_rest_mends_the_limbs_of_a_data_gen_body():
    """A body of another shape, at rest: the truth with 4 mm of noise, re-made by the driving
    body's turns, comes back far truer (the same joint angles turn both bodies' pieces alike)."""
    config = TripletConfig(split="seen", length=1, seed=3, target_rest_prob=1.0)
    trip = make_triplet(config, 0)
    t = TripletDataset.tensors(trip)
    gt = t["ground_truth"].double()
    noisy = gt + 0.004 * torch.randn(gt.shape, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    out = DrivingTurns(t["target"], t["target_faces"], driving_rest(config, trip))(noisy, t["driving"])
    f = t["target_faces"]
    assert float(normal_error_deg(out, gt, f).mean()) < 0.5 * float(normal_error_deg(noisy, gt, f).mean())
    assert float(pmd(out, gt)) < float(pmd(noisy, gt))


def test_driving_rest_is_the_body_the_frames_are_posed_from():
    config = TripletConfig(split="seen", length=2, seed=0, driving_rest_prob=1.0)  # frames at rest
    trip = make_triplet(config, 1)
    rest = driving_rest(config, trip)
    assert rest.shape == trip.driving.shape[1:]
    assert np.allclose(rest, trip.driving[0], atol=1e-9)
    with pytest.raises(ValueError, match="cached"):
        driving_rest(config, type(trip)(**{**trip.__dict__, "info": {"repr": "..."}}))


def test_transfer_re_makes_the_centred_answer_and_checks_its_inputs():
    model = tiny_wrapped_model()
    v, f = _tube()
    # the tube turned, twice over, as the driving sequence (float32 values: what transfer computes with)
    rest = torch.from_numpy(np.stack([v, 1.5 * v])).float().double()  # (2, N1, 3)
    driving = torch.stack([torch.stack([r @ torch.from_numpy(_turn(np.eye(3), a)).T for a in (0.2, 0.5, 0.9)])
                           for r in rest]).float().double()  # (2, 3, N1, 3)
    target = torch.from_numpy(v)[None].expand(2, -1, -1).contiguous()
    with pytest.raises(InputError, match="driving_rest .* needs the target's triangles"):
        transfer(model, driving, target, driving_rest=rest)
    with pytest.raises(InputError, match="driving_rest must be the driving body at rest"):
        transfer(model, driving, target, driving_rest=rest[:, :60], target_faces=f)
    with pytest.raises(InputError, match="driving_rest must be the driving body at rest"):
        transfer(model, driving, target, driving_rest=torch.cat([rest, rest]), target_faces=f)
    plain = transfer(model, driving, target)
    out = transfer(model, driving, target, driving_rest=rest, target_faces=f)
    centred = centre(target)
    for b in range(2):  # without via_rest the target is its own rest
        expected = DrivingTurns(centred[b], f, centre(rest)[b])(plain[b], centre(driving[b]))
        assert float((out[b] - expected).abs().max()) < 1e-6
    assert float((out - plain).abs().max()) > 1e-4
    # refined, the target's own refiner (built by transfer) is reused for a target that is its own rest
    refined = transfer(model, driving, target, rigid=True, target_faces=f)
    out = transfer(model, driving, target, rigid=True, driving_rest=rest, target_faces=f)
    for b in range(2):
        expected = DrivingTurns(centred[b], f, centre(rest)[b])(refined[b], centre(driving[b]))
        assert float((out[b] - expected).abs().max()) < 1e-6
    with pytest.raises(InputError, match=rf"driving frames \(T, {len(v)}, 3\)"):
        DrivingTurns(v, f, rest[0])(plain[0], driving[0, :, :60])
    with pytest.raises(InputError, match="driving body at rest"):
        DrivingTurns(v, f, rest[0, :2])
    with pytest.raises(InputError, match="share"):
        DrivingTurns(v, f, rest[0], share=1.5)


def test_evaluate_scores_the_re_made_answer_on_both_paths():
    model = tiny_wrapped_model().float()
    plain = evaluate(model, "seen", samples=2, batch_size=2, via_rest=True)
    made = evaluate(model, "seen", samples=2, batch_size=2, via_rest=True, driving_turns=True)
    assert made["no_motion_pmd"] == plain["no_motion_pmd"]
    assert made["normal_error_deg"] != plain["normal_error_deg"]
    windowed = evaluate(model, "seen", samples=2, batch_size=2, via_rest=True, driving_turns=True, window=3)
    # The one-sample-at-a-time path (through `transfer`) scores the same answers, but for the patches:
    # their anchors are farthest-point samples of each posed target's estimate at rest, which float
    # rounding moves between a batch of two and one (without the turns the paths agree to 3e-6).
    assert windowed["pmd"] == pytest.approx(made["pmd"], rel=2e-3)
    assert abs(windowed["pmd"] - made["pmd"]) < 0.01 * abs(made["pmd"] - plain["pmd"])
    for score in (evaluate, evaluate_bodies):
        with pytest.raises(ValueError, match="driving_turns needs via_rest"):
            score(model, samples=2, driving_turns=True, **({"split": "seen"} if score is evaluate else {}))


def test_cli_transfer_driving_turns(tmp_path, capsys):
    v, f = _tube()
    mesh = tmp_path / "tube.obj"
    trimesh.Trimesh(v, f, process=False).export(mesh)
    out = tmp_path / "out"
    assert cli(["transfer", "--motion", "walk", "--frames", "3", "--target", str(mesh), "--out", str(out),
                "--driving-turns"]) == 0
    assert len(list(out.glob("frame_*.obj"))) == 3
    box = tmp_path / "box.obj"
    trimesh.creation.box().export(box)
    capsys.readouterr()
    for flags, message in ((["--motion", "walk", "--driving-rest", str(mesh)], "a built-in --motion knows its body at rest"),
                           (["--driving", str(out), "--driving-turns"], "--driving-turns needs the driving body at rest"),
                           (["--driving", str(out), "--driving-rest", str(box)],
                            f"--driving-rest must have the driving frames' {len(v)} vertices")):
        assert cli(["transfer", *flags, "--target", str(mesh), "--out", str(tmp_path / "x")]) == 2
        assert message in capsys.readouterr().err
