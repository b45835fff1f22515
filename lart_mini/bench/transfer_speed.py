"""`lart-mini bench-speed`: transfer as the user gets it, against an NPT-size peer, in one run.

Absolute times differ from machine to machine, so every figure that matters is a ratio
measured in the same run: LART against a per-frame model of NPT's published sizes (encoder
3-64-128-1024, decoder 1027 / 513 / 256, random weights: speed does not depend on them), the
achieved GFLOP/s against the fp32 matrix-multiply rate measured beside it, and ms per frame
per 1,000 target vertices at each size against the 6,890-vertex figure. Each size is timed
in a fresh process, so its peak memory is its own (`speed.measure_sizes`).

Targets beyond the detailed template's 28,000 vertices are points of the same surface: the
detailed target subdivided once (112,000 vertices), of which a fixed random subset is taken.

Glossary: T frames, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

import json
import platform
import statistics
import time
from functools import partial
from pathlib import Path

import numpy as np
import torch

from data_gen.atomic import atomic_open
from data_gen.dataset import TripletConfig, make_triplet
from lart_mini.network.config import LARTConfig
from lart_mini.network.model import LART
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.inference import CHECKPOINTS, PRETRAINED, transfer
from . import speed as sp
from .flops import matmul_rate, model_flops
from .report import _fmt

SIZES = (6_890, 28_000, 100_000)
REFERENCE = 6_890  # the SMPL-sized target every ratio is taken against


def cpu_model() -> str:
    """The CPU's model name (Linux /proc/cpuinfo), else what platform knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def npt_size_config() -> LARTConfig:
    """A per-frame model of NPT's published widths (about 6 M parameters), for timing only."""
    return LARTConfig.npt_baseline(channels=1024, encoder_widths=(64, 128), norm_weights="vertex")


def speed_inputs(path: Path, frames: int) -> Path:
    """An SMPL-sized driving sequence (frames, 6,890, 3) and 112,000 points of a detailed body, saved as npz."""
    import trimesh

    sample = make_triplet(TripletConfig(split="seen", frames=frames, driving_resolution="smpl",
                                        target_resolution="detailed", shuffle=False, length=1), 0)
    dense = trimesh.Trimesh(sample.target, sample.target_faces, process=False).subdivide()
    np.savez(path, driving=sample.driving.astype(np.float32), target=np.asarray(dense.vertices, np.float32))
    return path


def run(out: Path, frames: int = 9, repeats: int = 2, sizes=SIZES, reference: int = REFERENCE) -> dict:
    """Time LART (the shipped checkpoint) at every size and the NPT-size peer at `reference`; write bench-speed.json/.md.

    Every ratio is taken against `reference` target vertices (6,890; smaller only to test quickly).
    """
    sizes = sorted(set(sizes) | {reference})
    out.mkdir(parents=True, exist_ok=True)
    inputs = speed_inputs(out / "speed_inputs.npz", frames)
    start = time.perf_counter()
    lart = sp.measure_sizes(CHECKPOINTS / PRETRAINED, inputs, sizes, repeats)
    model, _ = load_model(CHECKPOINTS / PRETRAINED)
    torch.manual_seed(0)
    peer_model = LART(npt_size_config()).eval()
    data = np.load(inputs)
    driving = torch.tensor(data["driving"])                                          # (T, N1, 3)
    target = torch.tensor(sp.targets_of_size(data["target"], reference))            # (N2, 3)
    turns = in_turns({"lart": model, "peer": peer_model}, driving, target, rounds=repeats + 1)
    gemm = turns["gemm_gflops"]
    T, N1 = driving.shape[:2]
    peer = {"n2": reference, "ms_per_frame": turns["ms_per_frame"]["peer"],
            "gflop_per_frame": model_flops(peer_model.config, N1, reference, T)["total"] / T / 1e9,
            "executed_gflop_per_frame": sp.transfer_matmul_flops(peer_model, driving, target) / T / 1e9,
            "params_millions": sum(p.numel() for p in peer_model.parameters()) / 1e6}
    layers = sp.dominant_layers(model, driving[None, :3], target[None])
    stages = stage_times(model, driving, target, rounds=repeats + 1)
    ref = next(r for r in lart if r["n2"] == reference)
    for r in lart:
        r["gemm_share"] = r["gflops"] / gemm
        r["executed_gemm_share"] = r["executed_gflops"] / gemm
        r["ms_per_1000_vs_reference"] = (r["ms_per_frame"] / r["n2"]) / (ref["ms_per_frame"] / reference)
    result = {"machine": {"cpu": cpu_model(), "threads": torch.get_num_threads(), "torch": torch.__version__,
                          "python": platform.python_version(), "device": "cpu"},
              "frames": frames, "repeats": repeats, "reference": reference, "gemm_gflops": gemm, "lart": lart, "npt_size_peer": peer,
              "in_turns": turns, "speedup_vs_peer": turns["ms_per_frame"]["peer"] / turns["ms_per_frame"]["lart"],
              "dominant_layers": layers, "stages": stages,
              "memory_fit": _linear_fit(lart),
              "wall_s": time.perf_counter() - start}
    with atomic_open(out / "bench-speed.json") as fh:
        fh.write(json.dumps(result, indent=2).encode())
    with atomic_open(out / "bench-speed.md") as fh:
        fh.write(markdown(result).encode())
    inputs.unlink()
    return result


def stage_times(model: LART, driving: torch.Tensor, target: torch.Tensor, rounds: int) -> dict:
    """ms per output frame of `transfer`'s stages, as `windows.transfer_encoded` runs them (medians of `rounds`).

    "driving frames": each frame's encoding (`LART.encode_frames`, `ENCODE_FRAMES` at a
    time), of which "surface weights" (the k-d tree spacing, `density.surface_weights`) and
    "key sampling" (farthest points) are parts; "target": `prepare_target`, once for all
    frames; "decoding": attention and decoder, `frames_per_pass` frames at a time (with the
    temporal mixing, a few hundred numbers a frame). Outside torch's operators, so the
    profiler's shares do not show the k-d tree.

    Args:
        driving: (T, N1, 3), target: (N2, 3), metres, as `transfer` takes them.
    """
    from lart_mini.network.losses import centre
    from lart_mini.pipeline.inference import DECODE_CHUNK
    from lart_mini.pipeline.windows import ENCODE_FRAMES

    drv, tgt = centre(driving[None]), centre(target[None])
    T, per, chunk = drv.shape[1], 3, DECODE_CHUNK
    starts = range(0, T, ENCODE_FRAMES)
    parts = {
        "driving frames": lambda: [model.encode_frames(drv[:, s:s + ENCODE_FRAMES], chunk) for s in starts],
        "surface weights": lambda: [model.surface_weights(drv[:, s:s + ENCODE_FRAMES]) for s in starts],
        "key sampling": lambda: [None if model.attention is None else model.attention.key_indices(drv[:, s:s + ENCODE_FRAMES])
                                 for s in starts],
        "target": lambda: model.prepare_target(tgt, chunk=chunk),
    }
    times = {name: [] for name in [*parts, "decoding"]}
    with torch.inference_mode():
        frames = model.encode_frames(drv, chunk)
        prepared = model.prepare_target(tgt, chunk=chunk)
        codes = model.window_codes(frames)  # one window's codes: the decoding's cost does not depend on them
        decode = lambda: [model.decode_in_chunks(frames.frames(s, s + per), prepared, codes[:, s:s + per], chunk)  # noqa: E731
                          for s in range(0, T, per)]
        for _ in range(rounds):
            for name, fn in [*parts.items(), ("decoding", decode)]:
                times[name].append(sp.time_once(fn) / T * 1000)
    return {name: statistics.median(v) for name, v in times.items()}


def in_turns(models: dict, driving: torch.Tensor, target: torch.Tensor, rounds: int) -> dict:
    """ms per frame of `transfer` for each model and the fp32 GEMM rate, measured in turns.

    A shared machine's speed drifts (other tenants, clocks): on this repository's 2-core
    EPYC the same bench gave the peer 546 and 787 ms per frame in two runs minutes apart.
    Taking turns, `rounds` times, exposes every model and the GEMM probe to the same
    conditions, so their ratios hold when the absolute times move. Medians over rounds.

    Args:
        models: name -> LART. driving: (T, N1, 3), target: (N2, 3), metres.

    Returns:
        {"ms_per_frame": {name: ms}, "gemm_gflops": GFLOP/s, "rounds": rounds,
        "spread": {name: max / min of its rounds}}.
    """
    times = {name: [] for name in models}
    gemm = []
    T = driving.shape[0]
    with torch.inference_mode():
        for m in models.values():
            transfer(m, driving, target)  # warm-up
        for _ in range(rounds):
            for name, m in models.items():
                times[name].append(sp.time_once(partial(transfer, m, driving, target)) / T * 1000)
            gemm.append(matmul_rate(repeats=3))
    return {"ms_per_frame": {k: statistics.median(v) for k, v in times.items()},
            "gemm_gflops": statistics.median(gemm), "rounds": rounds,
            "spread": {k: max(v) / min(v) for k, v in times.items()}}


def _linear_fit(rows: list[dict]) -> dict | None:
    """Peak MiB = a + b N2 through the measured sizes, and the worst relative miss of the line."""
    pts = [(r["n2"], r["peak_mib"]) for r in rows if r["peak_mib"] is not None]
    if len(pts) < 2:
        return None
    n, mib = np.array(pts, dtype=float).T
    b, a = np.polyfit(n, mib, 1)
    return {"a": float(a), "b": float(b), "worst_miss": float(np.max(np.abs(a + b * n - mib) / mib))}


def markdown(r: dict) -> str:
    m = r["machine"]
    lines = ["# lart-mini bench-speed", "",
             f"Machine: {m['cpu']}, {m['threads']} threads, torch {m['torch']}, Python {m['python']}. "
             f"`transfer` of {r['frames']} SMPL-sized driving frames (N1 = 6,890), median of {r['repeats']} "
             f"runs after a warm-up, each size in a fresh process; fp32 GEMM rate measured in the same run: "
             f"{r['gemm_gflops']:.0f} GFLOP/s.", "",
             f"| N2 | ms per frame | ms per frame per 1,000 N2, vs {r['reference']:,} | peak memory (MiB) "
             "| model GFLOP per frame | its GFLOP/s | of GEMM rate | executed GFLOP per frame | its GFLOP/s "
             "| of GEMM rate |", "|---|---|---|---|---|---|---|---|---|---|"]
    for row in r["lart"]:
        lines.append(f"| {row['n2']:,} | {row['ms_per_frame']:.1f} | x{row['ms_per_1000_vs_reference']:.2f} "
                     f"| {_fmt(row['peak_mib'], 0)} | {row['gflop_per_frame']:.2f} | {row['gflops']:.0f} "
                     f"| {row['gemm_share']:.0%} | {row['executed_gflop_per_frame']:.2f} "
                     f"| {row['executed_gflops']:.0f} | {row['executed_gemm_share']:.0%} |")
    lines += ["", "*Model GFLOP*: the matrix multiplies of the model's layers, each output frame once "
              "(`bench.flops.model_flops`). *Executed*: what `transfer` multiplies (torch.profiler): the decoder's "
              "first layer is applied to the attention's K values and to each frame's pose code instead of to "
              "every vertex's latent, each decoder block's output Linears are merged with the Linear after it "
              "(`network.streaming`), and the chunked encoder recomputes its narrow first layers."]
    p, turns = r["npt_size_peer"], r["in_turns"]
    spread = ", ".join(f"{k} x{v:.2f}" for k, v in turns["spread"].items())
    lines += ["", f"NPT-size per-frame peer ({p['params_millions']:.1f} M parameters, encoder 3-64-128-1024, "
              f"decoder 1027 / 513 / 256) at N2 = {r['reference']:,}, through the same `transfer`: "
              f"{p['gflop_per_frame']:.1f} GFLOP per frame by its layers ({p['executed_gflop_per_frame']:.1f} executed). "
              f"Timed in turns with LART and the GEMM probe ({turns['rounds']} rounds, medians; slowest / fastest "
              f"round: {spread}): peer {turns['ms_per_frame']['peer']:.1f} ms per frame, LART "
              f"{turns['ms_per_frame']['lart']:.1f}; **LART is x{r['speedup_vs_peer']:.1f} faster** in this run. "
              "The GEMM rate above is the median of those turns."]
    fit = r["memory_fit"]
    if fit:
        lines.append(f"\nPeak memory (process peak RSS) against N2, a straight line: {fit['a']:.0f} MiB + "
                     f"{fit['b'] * 1000:.1f} MiB per 1,000 vertices, within {fit['worst_miss']:.0%} at every size.")
    d = r["dominant_layers"]
    lines += ["", f"Where the time goes (torch.profiler, `transfer` of 3 frames at N2 = {r['reference']:,}): matrix multiplies "
              f"{d['matmul_time_share']:.0%} of the operator time at {d['matmul_gflops']:.0f} GFLOP/s "
              f"({d['matmul_gflops'] / r['gemm_gflops']:.0%} of the GEMM rate); largest operators: "
              + ", ".join(f"{k} {v:.0%}" for k, v in d["ops"].items()) + "."]
    st = r["stages"]
    lines += ["", f"By stage (ms per output frame at N2 = {r['reference']:,}, medians of {r['repeats'] + 1} rounds): "
              f"driving frames {st['driving frames']:.1f} (of which surface weights {st['surface weights']:.1f}, "
              f"key sampling {st['key sampling']:.1f}), target {st['target']:.1f} (once for the "
              f"{r['frames']} frames), decoding {st['decoding']:.1f}."]
    return "\n".join(lines) + "\n"

