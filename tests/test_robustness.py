"""Long work survives a real SIGKILL; the same seed gives the same data and the same training."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from data_gen import DISTRIBUTION, FAMILIES, Motion, Shape, humanoid, pose
from data_gen.dataset import TripletConfig, make_triplet
from data_gen.motions import AMPLITUDE, FREQUENCY, frame_times
from data_gen.shapes import TRUNCATION
from lart_mini import LARTConfig
from lart_mini.pipeline.checkpoint import read_checkpoint
from lart_mini.pipeline.training import TrainConfig, train

from helpers import TINY

STEPS = 60


def _run_config(tmp_path):
    train_config = dict(steps=STEPS, batch_size=1, phase2_start=0.5, log_every=1, checkpoint_every=5, device="cpu")
    path = tmp_path / "tiny.json"
    path.write_text(json.dumps({"model": TINY, "train": train_config}))
    return path


def _cli(*args):
    return [sys.executable, "-m", "lart_mini.cli", "train", *args, "--quiet", "--threads", "1"]


def test_sigkill_mid_run_then_resume_ends_with_the_uninterrupted_weights(tmp_path):
    config = _run_config(tmp_path)
    subprocess.run(_cli("--config", str(config), "--out", str(tmp_path / "straight")), check=True, timeout=300)
    killed = tmp_path / "killed"
    proc = subprocess.Popen(_cli("--config", str(config), "--out", str(killed)))
    ckpt, deadline, seen = killed / "last.pt", time.time() + 240, 0
    while time.time() < deadline and proc.poll() is None:
        if ckpt.exists():
            try:
                seen = torch.load(ckpt, map_location="cpu", weights_only=True)["step"]
            except Exception:  # noqa: BLE001 - never half a file (atomic), but a race with the rename is fine
                pass
            if seen >= 10:
                break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)  # no cleanup handler can run: the real thing
    assert proc.wait(timeout=30) == -signal.SIGKILL
    at_kill = read_checkpoint(ckpt)["step"]  # still a whole, readable checkpoint
    assert 10 <= at_kill < STEPS
    subprocess.run(_cli("--config", str(config), "--out", str(killed), "--resume"), check=True, timeout=300)
    a, b = (read_checkpoint(d / "last.pt") for d in (tmp_path / "straight", killed))
    assert a["step"] == b["step"] == STEPS
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k
    steps = [json.loads(line)["step"] for line in (killed / "log.jsonl").read_text().splitlines()]
    assert steps == list(range(1, STEPS + 1))  # no gaps, no repeats
    assert not [p for p in killed.iterdir() if p.suffix == ".tmp"]  # a write cut by the kill is swept up


def test_same_seed_same_data_and_same_training(tmp_path):
    config = TripletConfig(split="train", frames=3, seed=5)
    a, b = make_triplet(config, 17), make_triplet(config, 17)
    for field in ("driving", "target", "ground_truth", "target_faces"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(make_triplet(TripletConfig(split="train", seed=6), 17).driving, a.driving)
    tc = TrainConfig(steps=4, batch_size=2, log_every=1, checkpoint_every=4, device="cpu", phase2_start=0.5)
    runs = [read_checkpoint(train(LARTConfig(**TINY), tc, tmp_path / name, progress=False)) for name in "ab"]
    for k in runs[0]["model"]:
        assert torch.equal(runs[0]["model"][k], runs[1]["model"][k]), k


def _shapes():
    return st.builds(Shape, **{name: st.floats(mean - TRUNCATION * sd, mean + TRUNCATION * sd)
                               for name, (mean, sd) in DISTRIBUTION.items() if name != "belly"},
                     belly=st.floats(0.0, DISTRIBUTION["belly"][0] + TRUNCATION * DISTRIBUTION["belly"][1]))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=_shapes(), family=st.sampled_from(sorted(FAMILIES)), amp=st.floats(*AMPLITUDE),
       freq=st.floats(*FREQUENCY), phase=st.floats(0, 2 * np.pi), side=st.sampled_from([-1, 1]),
       start=st.floats(0, 4))
def test_any_shape_and_motion_in_range_gives_a_finite_non_degenerate_mesh(shape, family, amp, freq, phase, side, start):
    template = humanoid("small")
    motion = Motion(family, {"amp": amp, "freq": Motion.typical_freq(family) * freq, "phase": phase, "side": side})
    frames = pose(template, shape, motion, frame_times(3, start=start))
    assert frames.shape == (3, len(template.vertices), 3) and np.isfinite(frames).all()
    tri = frames[:, template.faces]                                             # (T, F, 3, 3)
    areas = np.linalg.norm(np.cross(tri[:, :, 1] - tri[:, :, 0], tri[:, :, 2] - tri[:, :, 0]), axis=-1) / 2
    assert areas.min() > 1e-9                                                   # no collapsed triangle
    height = np.ptp(frames[..., 1], axis=1)
    assert (height > 0.5).all() and (np.ptp(frames, axis=1).max() < 3.0)        # a body-sized thing
    rest = template.vertices
    edges = template.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    ratio = (np.linalg.norm(frames[:, edges[:, 0]] - frames[:, edges[:, 1]], axis=-1)
             / np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=-1) / (shape.height / 1.72))
    assert 0.05 < ratio.min() and ratio.max() < 4.0                             # no edge torn or crushed
