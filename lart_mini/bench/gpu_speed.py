"""Transfer speed on a GPU: ms per frame, fp32 and bf16 autocast, LART and the NPT-size peer.

`python -m lart_mini.bench.gpu_speed OUT` on a machine with CUDA writes OUT/bench-gpu.json
and .md: `transfer` of an SMPL-sized driving sequence onto 6,890 and 28,000 target
vertices, for the shipped checkpoint and the NPT-size per-frame peer of `bench-speed`,
each in fp32 and under bf16 autocast, with `transfer`'s CPU-sized chunks (the default) and
with the whole mesh and sequence in one pass. The paper quotes about 120 ms per frame on a
V100. Nothing here is needed by the tests or the notebooks; on a machine without CUDA it
runs on the CPU (slowly), which is how the tests check it at a small size.

Glossary: T frames, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

import json
import platform
import statistics
import sys
import tempfile
from contextlib import nullcontext
from functools import partial
from pathlib import Path

import numpy as np
import torch

from data_gen.atomic import atomic_open
from lart_mini.network.model import LART
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.inference import CHECKPOINTS, PRETRAINED, transfer
from lart_mini.pipeline.run_config import pick_device
from . import speed as sp
from .flops import matmul_rate
from .transfer_speed import cpu_model, npt_size_config, speed_inputs

SIZES = (6_890, 28_000)
PRECISIONS = ("fp32", "bf16")


def _autocast(precision: str, device: torch.device):
    if precision == "fp32":
        return nullcontext()
    if precision == "bf16":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")


def measure(device: str | torch.device = "auto", sizes=SIZES, frames: int = 30, repeats: int = 5,
            checkpoint: str | Path | None = None) -> dict:
    """Time `transfer` for every (model, precision, N2, chunking); the outputs' bf16 error too.

    Returns:
        {"machine", "frames", "repeats", "gemm_gflops", "rows"}; each row {"model", "precision",
        "n2", "chunks" ("default" or "whole"), "ms_per_frame", "peak_mib" (CUDA allocator
        peak, None on the CPU), "change_vs_fp32_default_m" (largest coordinate difference from the
        same model's fp32 output with default chunks, metres), "mean_change_vs_fp32_default_m"
        (its mean over coordinates)}.
    """
    device = pick_device(device) if isinstance(device, str) else device
    cuda = device.type == "cuda"
    sync = torch.cuda.synchronize if cuda else None
    model, _ = load_model(checkpoint or CHECKPOINTS / PRETRAINED, map_location=device)
    torch.manual_seed(0)
    models = {"lart": model.eval(), "npt_size_peer": LART(npt_size_config()).eval().to(device)}
    with tempfile.TemporaryDirectory() as tmp:
        data = np.load(speed_inputs(Path(tmp) / "inputs.npz", frames))
        driving, points = torch.tensor(data["driving"]), data["target"]  # (T, N1, 3), (112,000, 3)
    rows = []
    with torch.inference_mode():
        for size in sizes:
            target = torch.tensor(sp.targets_of_size(points, size))     # (N2, 3)
            for name, m in models.items():
                reference = None
                for precision in PRECISIONS:
                    for chunks in ("default", "whole"):
                        kw = {} if chunks == "default" else {"vertex_chunk": size, "frames_per_pass": frames}
                        run = partial(transfer, m, driving, target, **kw)
                        with _autocast(precision, device):
                            if cuda:
                                torch.cuda.reset_peak_memory_stats()
                            out = run()  # warm-up, the memory peak and the output
                            peak = torch.cuda.max_memory_allocated() / 2**20 if cuda else None
                            seconds = statistics.median(sp.time_once(run, sync) for _ in range(repeats))
                        out = out.float()
                        if reference is None:
                            reference = out
                        rows.append({"model": name, "precision": precision, "n2": size, "chunks": chunks,
                                     "ms_per_frame": seconds / frames * 1000, "peak_mib": peak,
                                     "change_vs_fp32_default_m": float((out - reference).abs().max()),
                                     "mean_change_vs_fp32_default_m": float((out - reference).abs().mean())})
    name = torch.cuda.get_device_name(device) if cuda else cpu_model()
    return {"machine": {"device": name, "torch": torch.__version__, "python": platform.python_version(),
                        "threads": torch.get_num_threads()},
            "frames": frames, "repeats": repeats, "gemm_gflops": matmul_rate(device=device), "rows": rows}


def markdown(r: dict) -> str:
    m = r["machine"]
    lines = ["# lart-mini GPU transfer speed", "",
             f"Device: {m['device']}, torch {m['torch']}, Python {m['python']}. `transfer` of {r['frames']} "
             f"SMPL-sized driving frames (N1 = 6,890), median of {r['repeats']} runs after a warm-up; fp32 GEMM "
             f"rate in the same run {r['gemm_gflops']:.0f} GFLOP/s. *default*: transfer's CPU-sized chunks; "
             "*whole*: every vertex and frame in one pass. The paper quotes about 120 ms per frame on a V100.", "",
             "| model | precision | N2 | chunks | ms per frame | peak MiB | change from fp32 with default chunks, "
             "mean / largest (mm) |", "|---|---|---|---|---|---|---|"]
    for row in r["rows"]:
        peak = "-" if row["peak_mib"] is None else f"{row['peak_mib']:.0f}"
        lines.append(f"| {row['model']} | {row['precision']} | {row['n2']:,} | {row['chunks']} "
                     f"| {row['ms_per_frame']:.2f} | {peak} | {row['mean_change_vs_fp32_default_m'] * 1000:.2f} "
                     f"/ {row['change_vs_fp32_default_m'] * 1000:.2f} |")
    return "\n".join(lines) + "\n"


def write(out: str | Path, result: dict) -> None:
    """OUT/bench-gpu.json and OUT/bench-gpu.md."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_open(out / "bench-gpu.json") as fh:
        fh.write(json.dumps(result, indent=2).encode())
    with atomic_open(out / "bench-gpu.md") as fh:
        fh.write(markdown(result).encode())


if __name__ == "__main__":  # python -m lart_mini.bench.gpu_speed OUT
    if len(sys.argv) != 2:
        sys.exit("usage: python -m lart_mini.bench.gpu_speed OUT")
    if not torch.cuda.is_available():
        print("no CUDA device: timing on the CPU instead", file=sys.stderr)
    result = measure()
    write(sys.argv[1], result)
    print(markdown(result))
