"""`lart-mini bench`: quality and cost side by side, measured in one run on one machine.

Sections (each a table in bench.md and a key in bench.json):
    quality   PMD x 1e-4 on seen / unseen motions of five variants trained with the same
              budget in this run (the analogue of the paper's tables 1 and 2);
    interp    middle frames: latent interpolation vs linear interpolation of the driving
              vertices followed by transfer;
    denoise   PMD against the noise level on the driving sequence;
    speed     ms per frame of a 30-frame sequence, peak memory, GFLOP per frame counted
              from the layer sizes, achieved GFLOP/s against the measured matrix-multiply
              rate, and the settings tried (threads, inference mode, attention backends,
              torch.compile).

Training runs live in the work folder and resume when the bench is rerun, so a bench
that is cut off loses at most one checkpoint interval per variant.
"""
from __future__ import annotations

import json
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch

from data_gen import Shape, humanoid, make_triplet, shaped_rest
from data_gen.atomic import atomic_open
from data_gen.dataset import TripletConfig, centre

from lart_mini.network.config import LARTConfig
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.inference import denoise, interpolate, transfer
from lart_mini.pipeline.run_config import TrainConfig, pick_device
from lart_mini.pipeline.training import train
from .flops import matmul_rate
from .report import markdown, memory_fit
from .train_speed import measure as measure_training


@dataclass(frozen=True)
class Budget:
    """How much a bench run trains and measures.

    Attributes:
        steps, batch_size: training budget of every variant (the same for all).
        eval_samples: samples per split for the quality table.
        interp_samples, denoise_samples: samples per split / noise level.
        sizes: target vertex counts N2 for the speed table.
        frames: length of the timed sequence. repeats: timed runs (the median is kept).
        compile: also try torch.compile (minutes of compilation on a CPU).
    """

    steps: int
    batch_size: int
    eval_samples: int
    interp_samples: int
    denoise_samples: int
    sizes: tuple[int, ...]
    frames: int
    repeats: int
    compile: bool


BUDGETS = {
    # the CI smoke check: every code path, no meaningful numbers
    "smoke": Budget(2, 2, 4, 2, 2, (1000,), 6, 1, False),
    "quick": Budget(150, 4, 32, 8, 8, (1000, 6890), 30, 2, False),
    "full": Budget(1500, 4, 128, 32, 16, (1000, 2000, 4000, 6890, 14000, 28000), 30, 3, True),
}
#: Variant name -> (model config, train-config overrides, evaluation window).
VARIANTS = {
    "NPT-style (per frame)": (LARTConfig.npt_baseline(), {}, None),
    "LART single frame": (LARTConfig(), {"frames": 1}, 1),
    "LART without metric loss": (LARTConfig(metric_weight=0.0), {}, None),
    "LART": (LARTConfig(), {}, None),
}
NOISE = (0.0, 0.005, 0.01, 0.02, 0.04, 0.08)  # metres
SPEED_DRIVING = "smpl"   # the timed driving sequence: 6,890 vertices, as SMPL
TIMED_SIZE = 6890        # where the settings (threads, backends, compile) are compared


def machine() -> dict:
    """What the numbers were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info = {"cpu": cpu, "cores": os.cpu_count(), "torch": torch.__version__, "threads": torch.get_num_threads(),
            "python": platform.python_version(), "device": str(pick_device())}
    if torch.cuda.is_available():
        info["gpu"] = torch.cuda.get_device_name()
    return info


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name.lower()).strip("_")


def train_variants(budget: Budget, work: Path, progress: bool) -> dict:
    """Train (or resume) every variant with the same budget; return name -> (model, seconds)."""
    # The shipped recipe's data: half the training samples are exploring motions.
    base = TrainConfig(steps=budget.steps, batch_size=budget.batch_size, seed=0, explore_prob=0.5,
                       log_every=max(1, budget.steps // 50), checkpoint_every=max(1, budget.steps // 12))
    trained = {}
    for name, (model_config, overrides, _) in VARIANTS.items():
        run = work / _slug(name)
        ckpt = run / "last.pt"
        done = ckpt.exists() and torch.load(ckpt, map_location="cpu", weights_only=True)["step"] >= budget.steps
        if not done:
            train(model_config, replace(base, **overrides), run, resume=ckpt.exists(), progress=progress)
        model, payload = load_model(ckpt, map_location=pick_device())
        trained[name] = (model, payload["metrics"]["elapsed_s"])
    return trained


def quality(trained: dict, budget: Budget) -> list[dict]:
    rows = []
    for split in ("seen", "unseen"):
        base = evaluate(None, split, samples=budget.eval_samples)
        rows.append({"method": "no motion", "split": split, "pmd": base["no_motion_pmd"], "train_s": 0.0,
                     "samples_per_s": None})
        for name, (model, seconds) in trained.items():
            r = evaluate(model, split, samples=budget.eval_samples, window=VARIANTS[name][2])
            rows.append({"method": name, "split": split, "pmd": r["pmd"], "train_s": seconds,
                         "samples_per_s": budget.steps * budget.batch_size / seconds})
    return rows


def interpolation(model, budget: Budget) -> list[dict]:
    """PMD of the 3 middle frames of 5 (2 frames apart: the span phase 2 trains on)."""
    rows = []
    for split in ("seen", "unseen"):
        config = TripletConfig(split=split, frames=5, frame_step=2, length=budget.interp_samples)
        err = {"latent interpolation": [], "linear driving, then transfer": [], "true driving (reference)": []}
        for i in range(budget.interp_samples):
            s = make_triplet(config, i)
            drv, tgt, gt = (torch.tensor(a) for a in (s.driving, s.target, s.ground_truth))
            alpha = torch.linspace(0, 1, 5)[:, None, None]
            linear = (1 - alpha) * drv[0] + alpha * drv[-1]                        # (5, N1, 3)
            outs = {"latent interpolation": interpolate(model, drv[0], drv[-1], tgt, steps=5),
                    "linear driving, then transfer": transfer(model, linear, tgt),
                    "true driving (reference)": transfer(model, drv, tgt)}
            for key, out in outs.items():
                err[key].append(float(pmd(out[1:4], gt[1:4])))
        rows += [{"method": k, "split": split, "pmd": float(np.mean(v))} for k, v in err.items()]
    return rows


def denoising(model, budget: Budget) -> list[dict]:
    """Noisy driving sequence -> transfer onto the same body's clean rest mesh (paper 4.5)."""
    rows, rng = [], np.random.default_rng(0)
    config = TripletConfig(split="seen", frames=3, shuffle=False, length=budget.denoise_samples)
    samples = [make_triplet(config, i) for i in range(budget.denoise_samples)]
    templates = [torch.tensor(centre(shaped_rest(humanoid("small"), Shape(**s.info["driving_shape"]))[0]))
                 for s in samples]
    for sigma in NOISE:
        noisy_err, out_err = [], []
        for s, template in zip(samples, templates):
            clean = torch.tensor(s.driving)
            noisy = clean + torch.tensor(rng.normal(0, sigma, clean.shape), dtype=torch.float32)
            noisy_err.append(float(pmd(noisy, clean)))
            out_err.append(float(pmd(denoise(model, noisy, template), clean)))
        rows.append({"sigma_m": sigma, "noisy_pmd": float(np.mean(noisy_err)), "denoised_pmd": float(np.mean(out_err))})
    return rows


def speed(model_path: Path, budget: Budget, work: Path) -> dict:
    from . import speed as sp

    sample = make_triplet(TripletConfig(split="seen", frames=budget.frames, driving_resolution=SPEED_DRIVING,
                                        target_resolution="detailed", shuffle=False, length=1), 0)
    inputs = work / "speed_inputs.npz"
    np.savez(inputs, driving=sample.driving, target=sample.target)
    sizes = sp.measure_sizes(model_path, inputs, budget.sizes, budget.repeats)
    device = pick_device()
    model, _ = load_model(model_path, map_location=device)
    n2 = min(TIMED_SIZE, len(sample.target))
    driving = torch.tensor(sample.driving[None, :3], dtype=torch.float32, device=device)                  # (1, 3, N1, 3)
    target = torch.tensor(sp.targets_of_size(sample.target, n2)[None], dtype=torch.float32, device=device)  # (1, N2, 3)
    out = {"sizes": sizes, "matmul_gflops": matmul_rate(device=device),
           "settings": sp.settings(model, driving, target, budget.repeats, budget.compile),
           "window": {"n1": int(driving.shape[2]), "n2": n2, "frames": 3}}
    if device.type == "cpu":
        out["dominant_layers"] = sp.dominant_layers(model, driving, target)
    start, count = time.perf_counter(), 4 * budget.batch_size
    config = TripletConfig(split="train")
    for i in range(count):
        make_triplet(config, i)
    out["data_samples_per_s"] = count / (time.perf_counter() - start)
    return out


def run_bench(budget_name: str, out: Path, work: Path, progress: bool = True, force: bool = False) -> dict:
    """Run every section and write out/bench.json and out/bench.md; return the result."""
    if budget_name not in BUDGETS:
        raise ValueError(f"budget must be one of {sorted(BUDGETS)}, got {budget_name!r}")
    budget = BUDGETS[budget_name]
    files = [out / "bench.json", out / "bench.md"]
    if any(f.exists() for f in files) and not force:
        raise FileExistsError(f"{out} already holds a bench result; pass --force to replace it")
    start = time.perf_counter()
    work.mkdir(parents=True, exist_ok=True)
    result = {"budget_name": budget_name, "budget": asdict(budget), "machine": machine(),
              "command": " ".join(["lart-mini", *sys.argv[1:]]) if sys.argv[0].endswith(("lart-mini", "cli.py"))
              else f"run_bench({budget_name!r})",
              "date": time.strftime("%Y-%m-%d")}
    trained = train_variants(budget, work, progress)
    result["quality"] = quality(trained, budget)
    lart = trained["LART"][0]
    result["interp"] = interpolation(lart, budget)
    result["denoise"] = denoising(lart, budget)
    result["speed"] = speed(work / _slug("LART") / "last.pt", budget, work)
    result["training_speed"] = measure_training(steps=budget.repeats * 2)
    fit = memory_fit(result["speed"]["sizes"])
    if fit:
        result["speed"]["memory_fit"] = fit
    result["wall_s"] = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    with atomic_open(files[0]) as fh:
        fh.write(json.dumps(result, indent=2).encode())
    with atomic_open(files[1]) as fh:
        fh.write(markdown(result).encode())
    return result
