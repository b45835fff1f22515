"""Training, checkpoints, evaluation and inference: round trips, exact resume, sliding windows."""
import json
import shutil
from dataclasses import replace

import pytest
import torch

from lart_mini import LART, LARTConfig
from lart_mini.pipeline.checkpoint import CheckpointError, file_sha256, load_model, read_checkpoint, save_checkpoint
from lart_mini.cli import main as cli
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.inference import interpolate, transfer
from lart_mini.network.losses import pmd
from lart_mini.pipeline.run_config import TrainConfig, lineage, load_run_config, pick_device
from lart_mini.pipeline.batches import _datasets, batch_for_step
from lart_mini.pipeline.training import train, train_lineage
from lart_mini.pipeline.weight_mix import mix_weights, released_model

from helpers import TINY


def _tiny_model(**kw):
    torch.manual_seed(0)
    model = LART(LARTConfig(**{**TINY, **kw}))
    with torch.no_grad():  # gamma = 0 at init would hide the attention path
        model.attention.gamma.fill_(0.5)
    return model.eval()


def _centre(x):
    """An independent reference for the centring that transfer and interpolate apply."""
    return x - (x.amax(-2, keepdim=True) + x.amin(-2, keepdim=True)) / 2


def _tiny_train_config(**kw):
    return TrainConfig(**{"steps": 6, "batch_size": 1, "log_every": 1, "checkpoint_every": 3,
                          "phase2_start": 0.5, "device": "cpu", **kw})


def test_checkpoint_round_trip(tmp_path):
    model = _tiny_model()
    path = save_checkpoint(tmp_path / "m.pt", model, step=7, metrics={"pmd": 1.5})
    back, payload = load_model(path)
    assert payload["step"] == 7 and payload["metrics"] == {"pmd": 1.5}
    assert back.config == model.config
    driving, target = torch.randn(1, 3, 20, 3), torch.randn(1, 25, 3)
    torch.testing.assert_close(back(driving, target), model(driving, target), rtol=0, atol=0)


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    model = _tiny_model()
    path = save_checkpoint(tmp_path / "m.pt", model, step=1)
    before = path.read_bytes()

    def broken_save(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, model, step=2)
    assert path.read_bytes() == before  # the old checkpoint survives
    assert list(tmp_path.iterdir()) == [path]  # and no temporary file is left behind


def test_bad_checkpoints_give_clear_errors(tmp_path):
    model = _tiny_model()
    good = save_checkpoint(tmp_path / "m.pt", model)
    truncated = tmp_path / "t.pt"
    truncated.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2])
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        read_checkpoint(truncated)
    foreign = tmp_path / "f.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(CheckpointError, match="not a lart_mini checkpoint"):
        read_checkpoint(foreign)
    with pytest.raises(FileNotFoundError):
        read_checkpoint(tmp_path / "missing.pt")
    payload = torch.load(good, weights_only=True)
    payload["format_version"] = 99
    torch.save(payload, tmp_path / "v.pt")
    with pytest.raises(CheckpointError, match="format 99"):
        read_checkpoint(tmp_path / "v.pt")


def test_batches_depend_only_on_the_step():
    phase1, _ = _datasets(_tiny_train_config())
    a, b = batch_for_step(phase1, 4, 2), batch_for_step(phase1, 4, 2)
    torch.testing.assert_close(a["ground_truth"], b["ground_truth"], rtol=0, atol=0)
    c = batch_for_step(phase1, 5, 2)
    assert not torch.equal(a["ground_truth"], c["ground_truth"])


@pytest.mark.parametrize("decode_vertices", [0, 300])
def test_resume_ends_with_the_same_weights_as_an_uninterrupted_run(tmp_path, decode_vertices):
    # with a vertex subset, the subsets come from the saved generator: resuming redraws them exactly
    mc, tc = LARTConfig(**TINY), _tiny_train_config(decode_vertices=decode_vertices)
    straight = train(mc, tc, tmp_path / "a", progress=False)
    assert read_checkpoint(straight)["step"] == 6
    # the same run, killed right after its step-3 checkpoint, then resumed
    mid = tmp_path / "b"
    _train_until(mc, tc, mid, stop_after=3)
    resumed = train(mc, tc, mid, resume=True, progress=False)
    a, b = read_checkpoint(straight)["model"], read_checkpoint(resumed)["model"]
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0, msg=k)
    steps = [json.loads(line)["step"] for line in (mid / "log.jsonl").read_text().splitlines()]
    assert steps == [1, 2, 3, 4, 5, 6]  # the log has no gaps and no repeats
    assert "metric" in (mid / "log.jsonl").read_text()  # phase 2 ran


def test_data_workers_train_the_same_weights_and_a_resume_may_change_their_number(tmp_path):
    # the batches are a pure function of the step, so where they are made changes nothing
    mc, tc = LARTConfig(**TINY), _tiny_train_config()
    here = train(mc, tc, tmp_path / "here", progress=False)
    mid = tmp_path / "workers"
    _train_until(mc, tc, mid, stop_after=3, data_workers=2)
    resumed = train(mc, tc, mid, resume=True, progress=False, data_workers=1)
    a, b = read_checkpoint(here)["model"], read_checkpoint(resumed)["model"]
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="data_workers must be >= 0"):
        train(mc, tc, tmp_path / "bad", progress=False, data_workers=-1)


def _train_until(mc, tc, out, stop_after, data_workers=0):
    """Run `train` and kill it (an exception) right after the checkpoint at `stop_after`."""
    import lart_mini.pipeline.training as train_module

    real_save = train_module.save_checkpoint

    def save_then_die(path, model, step, *args, **kwargs):
        real_save(path, model, step, *args, **kwargs)
        if step == stop_after:
            raise KeyboardInterrupt("stopped")

    train_module.save_checkpoint = save_then_die
    try:
        with pytest.raises(KeyboardInterrupt):
            train(mc, tc, out, progress=False, data_workers=data_workers)
    finally:
        train_module.save_checkpoint = real_save
    # a partly written log past the checkpoint must not survive the resume
    with open(out / "log.jsonl", "a") as fh:
        fh.write(json.dumps({"step": 4, "rec": 0.0}) + "\n")


def test_existing_run_is_not_overwritten_and_settings_must_match(tmp_path):
    mc, tc = LARTConfig(**TINY), _tiny_train_config(steps=2, checkpoint_every=1)
    train(mc, tc, tmp_path, progress=False)
    with pytest.raises(FileExistsError, match="--resume"):
        train(mc, tc, tmp_path, progress=False)
    with pytest.raises(ValueError, match="other settings"):
        train(mc, _tiny_train_config(steps=2, checkpoint_every=1, lr=1.0), tmp_path, resume=True, progress=False)


def test_sliding_window_transfer_equals_one_forward_pass_when_it_fits():
    model = _tiny_model()
    driving, target = 0.3 * torch.randn(3, 20, 3), 0.3 * torch.randn(25, 3)  # human scale: no rescale
    expected = model(_centre(driving)[None], _centre(target)[None])[0]
    torch.testing.assert_close(transfer(model, driving, target, window=3), expected)


def test_sliding_window_transfer_covers_long_sequences_and_blends_overlaps():
    model = _tiny_model()
    driving, target = 0.3 * torch.randn(10, 20, 3), 0.3 * torch.randn(25, 3)
    out = transfer(model, driving, target, window=3, overlap=1)
    assert out.shape == (10, 25, 3) and torch.isfinite(out).all()
    # with no overlap, each frame is exactly one window's output
    plain = transfer(model, driving, target, window=5, overlap=0)
    torch.testing.assert_close(plain[5:], model(_centre(driving)[None, 5:], _centre(target)[None])[0])
    with pytest.raises(ValueError, match="overlap"):
        transfer(model, driving, target, window=3, overlap=3)


def test_interpolation_end_points_are_the_decoded_frames():
    model = _tiny_model()
    start, end, target = 0.3 * torch.randn(20, 3), 0.3 * torch.randn(20, 3), 0.3 * torch.randn(25, 3)
    frames = interpolate(model, start, end, target, steps=5)
    assert frames.shape == (5, 25, 3)
    both = model(_centre(torch.stack([start, end]))[None], _centre(target)[None])[0]
    torch.testing.assert_close(frames[0], both[0])
    torch.testing.assert_close(frames[-1], both[1])


def test_evaluate_reports_the_no_motion_baseline():
    out = evaluate(None, "seen", samples=3, batch_size=2)
    from data_gen import TripletConfig, make_triplet

    by_hand = [pmd(torch.tensor(t.target)[None].expand(3, -1, -1), torch.tensor(t.ground_truth))
               for t in (make_triplet(TripletConfig(split="seen", length=3), i) for i in range(3))]
    assert abs(out["no_motion_pmd"] - float(torch.stack(by_hand).mean())) < 1e-9
    scored = evaluate(_tiny_model(), "unseen", samples=4, batch_size=2)
    assert scored["pmd"] > 0 and "no_motion_pmd" in scored
    for family, r in scored["families"].items():  # every family with its own interval around its mean
        lo, hi = r["pmd_ci95"]
        assert lo <= r["pmd"] <= hi and r["samples"] >= 1, family
    assert sum(r["samples"] for r in scored["families"].values()) == 4


def test_run_configs_load_and_cli_evaluates_a_checkpoint(tmp_path, capsys):
    for name in ("lart_small", "npt_small"):
        from pathlib import Path

        import lart_mini

        mc, tc = load_run_config(Path(lart_mini.__file__).parent / "configs" / f"{name}.json")
        assert tc.steps > 0
    assert not mc.use_attention and mc.metric_weight == 0  # the baseline is the NPT-style model
    path = save_checkpoint(tmp_path / "m.pt", _tiny_model())
    assert cli(["evaluate", "--checkpoint", str(path), "--samples", "2", "--json", str(tmp_path / "r.json")]) == 0
    assert "| seen | 2 |" in capsys.readouterr().out
    assert json.loads((tmp_path / "r.json").read_text())["results"][1]["split"] == "unseen"
    assert cli(["evaluate", "--checkpoint", str(tmp_path / "nope.pt")]) == 2


def test_release_writes_weights_log_and_the_full_evaluation(tmp_path, monkeypatch, capsys):
    import lart_mini.pipeline.inference

    run = tmp_path / "run"
    train(LARTConfig(**TINY), _tiny_train_config(steps=2), run, progress=False)
    monkeypatch.setattr(lart_mini.pipeline.inference, "CHECKPOINTS", tmp_path / "shipped")
    (tmp_path / "shipped").mkdir()
    assert cli(["release", str(run), "tiny", "--samples", "2", "--body-samples", "1"]) == 0
    ev = json.loads((tmp_path / "shipped" / "tiny.eval.json").read_text())
    assert [r["split"] for r in ev["results"]] == ["seen", "unseen"]
    assert set(ev["results"][1]["families"]) <= {"kick", "bow", "jump"}
    assert ev["seen_smpl"]["samples"] == 1 and "subdivided_extremities" in ev["bodies"]
    assert "| seen, 6,890-vertex target | 1 |" in (tmp_path / "shipped" / "tiny.eval.md").read_text()
    back, payload = load_model(tmp_path / "shipped" / "tiny.pt")
    assert payload["metrics"]["bodies"] == ev["bodies"] and "optimizer" not in payload
    assert cli(["release", str(run), "tiny"]) == 2  # never overwritten without --force


def test_auto_device_takes_cuda_only_when_there_is_one(monkeypatch):
    # both branches on any machine: CUDA is faked present, then absent
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert pick_device("auto") == torch.device("cuda") and pick_device("cpu") == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert pick_device("auto") == torch.device("cpu")


def test_fine_tuning_starts_from_the_given_checkpoints_weights(tmp_path):
    mc = LARTConfig(**TINY)
    first = train(mc, _tiny_train_config(steps=2, checkpoint_every=2), tmp_path / "a", progress=False)
    start = read_checkpoint(first)["model"]
    # one step at lr 0 leaves the weights where they started: exactly the checkpoint's
    tc = _tiny_train_config(steps=1, lr=0.0, init_from=str(first))
    out = train(mc, tc, tmp_path / "b", progress=False)
    for k, v in read_checkpoint(out)["model"].items():
        torch.testing.assert_close(v, start[k], rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="another config"):
        train(LARTConfig(**{**TINY, "channels": 10}), tc, tmp_path / "c", progress=False)
    # the norms' averaging holds no parameters: a vertex-norm model fine-tunes into density norms
    other = "vertex" if mc.norm_weights == "density" else "density"
    out = train(LARTConfig(**{**TINY, "norm_weights": other}), tc, tmp_path / "d", progress=False)
    assert read_checkpoint(out)["config"]["norm_weights"] == other


def test_a_stopped_run_is_the_full_runs_first_steps_and_resumes_to_its_end(tmp_path):
    # stop_at ends the same trajectory early (the schedule stays the full run's): the stopped
    # run's weights are the full run's at that step, and resuming without stop_at finishes it
    mc, tc = LARTConfig(**TINY), _tiny_train_config(checkpoint_every=6)
    straight = train(mc, tc, tmp_path / "a", progress=False)
    stopped = train(mc, replace(tc, stop_at=4), tmp_path / "b", progress=False)
    assert read_checkpoint(stopped)["step"] == 4
    _train_until(mc, replace(tc, checkpoint_every=2), tmp_path / "c", stop_after=4)
    at4 = read_checkpoint(tmp_path / "c" / "last.pt")["model"]
    for k, v in read_checkpoint(stopped)["model"].items():
        torch.testing.assert_close(v, at4[k], rtol=0, atol=0, msg=k)
    finished = train(mc, tc, tmp_path / "b", resume=True, progress=False)
    for k, v in read_checkpoint(finished)["model"].items():
        torch.testing.assert_close(v, read_checkpoint(straight)["model"][k], rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="stop_at"):
        replace(tc, stop_at=7)


def test_init_mix_ships_a_point_between_a_fine_tune_and_its_start(tmp_path, monkeypatch):
    import lart_mini.pipeline.inference

    mc = LARTConfig(**TINY)
    first = train(mc, _tiny_train_config(steps=2, checkpoint_every=2), tmp_path / "a", progress=False)
    tc = _tiny_train_config(steps=3, lr=1e-2, init_from=str(first))
    run = tmp_path / "b"
    train(mc, tc, run, progress=False)
    start, trained = read_checkpoint(first)["model"], read_checkpoint(run / "last.pt")["model"]
    moved = [k for k, v in trained.items() if v.is_floating_point() and not torch.equal(v, start[k])]
    assert moved  # else every mix would look right
    # released_model mixes by the run's own init_mix unless told otherwise
    assert all(torch.equal(v, trained[k]) for k, v in released_model(run / "last.pt")[0].state_dict().items())
    mixed, _, settings = released_model(run / "last.pt", 0.25)
    assert settings.init_mix == 0.25 and settings.init_from == str(first)
    for k, v in mixed.state_dict().items():
        want = 0.75 * trained[k] + 0.25 * start[k] if v.is_floating_point() else trained[k]
        torch.testing.assert_close(v, want, msg=k)
    # a finished run resumes under another init_mix: the mix never touched its trajectory
    assert train(mc, replace(tc, init_mix=0.5), run, resume=True, progress=False) == run / "last.pt"
    assert all(torch.equal(v, trained[k]) for k, v in read_checkpoint(run / "last.pt")["model"].items())
    # the release applies --init-mix and records it with the run's settings
    monkeypatch.setattr(lart_mini.pipeline.inference, "CHECKPOINTS", tmp_path / "shipped")
    (tmp_path / "shipped").mkdir()
    assert cli(["release", str(run), "tiny", "--samples", "1", "--body-samples", "1", "--init-mix", "0.25"]) == 0
    shipped_model, payload = load_model(tmp_path / "shipped" / "tiny.pt")
    assert payload["metrics"]["train_config"]["init_mix"] == 0.25
    for k, v in shipped_model.state_dict().items():
        torch.testing.assert_close(v, mixed.state_dict()[k], rtol=0, atol=0, msg=k)
    assert cli(["release", str(run), "tiny2", "--init-mix", "1.5"]) == 2  # a clear error, nothing written
    assert not (tmp_path / "shipped" / "tiny2.pt").exists()
    with pytest.raises(ValueError, match="init_from"):
        TrainConfig(init_mix=0.5)


def test_init_mix_finds_the_start_after_its_name_was_handed_to_another_model(tmp_path):
    # a fine-tune of a shipped name: after `ship`, that name holds the new model and the start is
    # a retired file beside it. The run's recorded SHA-256 leads released_model to the start.
    mc = LARTConfig(**TINY)
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    first = train(mc, _tiny_train_config(steps=2, checkpoint_every=2), tmp_path / "a", progress=False)
    name = shipped / "tiny.pt"
    shutil.copy(first, name)
    run, tc = tmp_path / "b", _tiny_train_config(steps=4, checkpoint_every=2, lr=1e-2, init_from=str(name), seed=5)
    train(mc, replace(tc, stop_at=2), run, progress=False)  # cut off half-way
    assert read_checkpoint(run / "last.pt")["metrics"]["init_from_sha256"] == file_sha256(first)
    # "ship": the start is renamed to a retired version and another model takes its name
    name.rename(shipped / "tiny_v1.pt")
    other = train(mc, _tiny_train_config(steps=2, checkpoint_every=2, seed=9), tmp_path / "c", progress=False)
    shutil.copy(other, name)
    train(mc, tc, run, resume=True, progress=False)  # the resume keeps the start's digest
    assert read_checkpoint(run / "last.pt")["metrics"]["init_from_sha256"] == file_sha256(first)
    mixed = released_model(run / "last.pt", 0.5)[0].state_dict()
    trained, start = read_checkpoint(run / "last.pt")["model"], read_checkpoint(first)["model"]
    for k, v in mixed.items():
        want = 0.5 * trained[k] + 0.5 * start[k] if v.is_floating_point() else trained[k]
        torch.testing.assert_close(v, want, rtol=0, atol=1e-7, msg=k)
    # the start gone: a clear error instead of a silent mix with the wrong weights
    (shipped / "tiny_v1.pt").unlink()
    with pytest.raises(ValueError, match="start is gone"):
        released_model(run / "last.pt", 0.5)
    unmixed = released_model(run / "last.pt")[0].state_dict()  # no mix asked: no start needed
    assert all(torch.equal(v, trained[k]) for k, v in unmixed.items())


def test_mix_weights_refuses_another_network():
    model = _tiny_model()
    other = _tiny_model(channels=10).state_dict()
    with pytest.raises(ValueError, match="cannot mix weights"):
        mix_weights(model, other, 0.5)
    own = {k: v.clone() for k, v in model.state_dict().items()}
    assert all(torch.equal(v, own[k]) for k, v in mix_weights(model, own, 0.5).state_dict().items())


def test_a_lineage_trains_the_run_it_fine_tunes_from_first(tmp_path):
    configs, runs = tmp_path / "configs", tmp_path / "runs"
    configs.mkdir()
    base = {"steps": 2, "batch_size": 1, "log_every": 1, "checkpoint_every": 2, "device": "cpu"}
    (configs / "first.json").write_text(json.dumps({"model": TINY, "train": base}))
    # lr 0: the second run's weights are exactly the first run's result
    (configs / "second.json").write_text(json.dumps(
        {"model": TINY, "train": {**base, "steps": 1, "lr": 0.0, "init_from": "first.pt"}}))
    out = train_lineage("second", runs, configs, progress=False)
    assert out == runs / "second" / "last.pt"
    first = read_checkpoint(runs / "first" / "last.pt")
    assert first["step"] == 2
    for k, v in read_checkpoint(out)["model"].items():
        torch.testing.assert_close(v, first["model"][k], rtol=0, atol=0, msg=k)
    assert read_checkpoint(out)["train_config"]["init_from"] == str(runs / "first" / "last.pt")
    # run again: both runs are found finished and nothing is retrained or overwritten
    stamp = (runs / "first" / "last.pt").stat().st_mtime_ns
    assert train_lineage("second", runs, configs, progress=False) == out
    assert (runs / "first" / "last.pt").stat().st_mtime_ns == stamp
    with pytest.raises(FileNotFoundError, match="no run config 'third'"):
        train_lineage("third", runs, configs, progress=False)
    # a run shipped with init_mix hands its mix, not its last step, to the run after it
    (configs / "mixed.json").write_text(json.dumps(
        {"model": TINY, "train": {**base, "lr": 1e-2, "init_from": "first.pt", "init_mix": 0.5}}))
    (configs / "after.json").write_text(json.dumps(
        {"model": TINY, "train": {**base, "steps": 1, "lr": 0.0, "init_from": "mixed.pt"}}))
    after = read_checkpoint(train_lineage("after", runs, configs, progress=False))["model"]
    trained = read_checkpoint(runs / "mixed" / "last.pt")["model"]
    assert any(not torch.equal(v, first["model"][k]) for k, v in trained.items() if v.is_floating_point())
    for k, v in after.items():
        want = (trained[k] + first["model"][k]) / 2 if v.is_floating_point() else trained[k]
        torch.testing.assert_close(v, want, msg=k)
    # the packaged chain behind the shipped checkpoint is whole: each config names the one before
    assert lineage("lart_small") == ["lart_small_v2", "lart_small_v3", "lart_small_v4", "lart_small_v5", "lart_small_v6", "lart_small_v7", "lart_small_v8", "lart_small_v9", "lart_small_v10", "lart_small_v11", "lart_small_v12", "lart_small_v13", "lart_small_v14", "lart_small_v15", "lart_small_v16", "lart_small_v17", "lart_small_v18", "lart_small_v19", "lart_small"]


def test_a_shipped_checkpoint_loads_by_name_with_or_without_its_suffix():
    from lart_mini.pipeline.inference import load_pretrained

    a, b = load_pretrained("hand_small"), load_pretrained("hand_small.pt")
    for (k, v), w in zip(a.state_dict().items(), b.state_dict().values()):
        torch.testing.assert_close(v, w, rtol=0, atol=0, msg=k)
    with pytest.raises(FileNotFoundError, match="the package ships: .*lart_small"):
        load_pretrained("lart_smal")


def test_cli_train_steps_below_the_configs_stop_at_runs_them_all(tmp_path, capsys):
    config = tmp_path / "cut.json"
    config.write_text(json.dumps({"model": TINY, "train": {"steps": 8, "stop_at": 6, "batch_size": 1, "log_every": 1,
                                                           "checkpoint_every": 2, "device": "cpu"}}))
    assert cli(["train", "--config", str(config), "--out", str(tmp_path / "run"), "--steps", "2", "--quiet"]) == 0
    assert "stop_at 6 is past --steps 2" in capsys.readouterr().out
    assert read_checkpoint(tmp_path / "run" / "last.pt")["step"] == 2
    assert cli(["train", "--config", str(config), "--out", str(tmp_path / "bad"), "--steps", "0"]) == 2
    assert "--steps must be >= 1" in capsys.readouterr().err
