"""bench.md: the tables of a `lart-mini bench` result (bench.json), and the memory-curve fit."""
from __future__ import annotations

import numpy as np

from .train_speed import throughput_markdown


def _fmt(x, digits=2):
    return "–" if x is None else f"{x:.{digits}f}"


def markdown(result: dict) -> str:
    m, b = result["machine"], result["budget"]
    lines = [f"# lart-mini bench ({result['budget_name']} budget)", "",
             f"Machine: {m['cpu']}, {m['cores']} cores, torch {m['torch']} with {m['threads']} threads, "
             f"device {m['device']}{', ' + m['gpu'] if 'gpu' in m else ''}; Python {m['python']}. "
             f"Written {result['date']} by `{result['command']}` in {result['wall_s'] / 60:.1f} min.", "",
             f"Budget of every trained variant: {b['steps']} steps x batch {b['batch_size']} "
             f"({b['steps'] * b['batch_size']} triplets, small 1,200-vertex bodies, T = 3); "
             f"{b['eval_samples']} evaluation samples per split.", "",
             "## Quality (PMD x 1e-4, lower is better; the paper's tables 1-2 analogue)", "",
             "| method | seen | unseen | training time (min) | training samples/s |", "|---|---|---|---|---|"]
    q = result["quality"]
    for name in dict.fromkeys(r["method"] for r in q):
        seen, unseen = (next(r for r in q if r["method"] == name and r["split"] == s) for s in ("seen", "unseen"))
        lines.append(f"| {name} | {seen['pmd'] * 1e4:.2f} | {unseen['pmd'] * 1e4:.2f} | "
                     f"{seen['train_s'] / 60:.1f} | {_fmt(seen['samples_per_s'], 1)} |")
    lines += ["", "## Interpolation (PMD x 1e-4 of the 3 middle frames of 5, frames 2 apart)", "",
              "| method | seen | unseen |", "|---|---|---|"]
    it = result["interp"]
    for name in dict.fromkeys(r["method"] for r in it):
        vals = [next(r for r in it if r["method"] == name and r["split"] == s)["pmd"] * 1e4 for s in ("seen", "unseen")]
        lines.append(f"| {name} | {vals[0]:.2f} | {vals[1]:.2f} |")
    lines += ["", "## Denoising (seen motions; PMD x 1e-4 against the clean sequence)", "",
              "| noise sigma (mm) | noisy input | denoised by LART |", "|---|---|---|"]
    for r in result["denoise"]:
        lines.append(f"| {r['sigma_m'] * 1000:.0f} | {r['noisy_pmd'] * 1e4:.2f} | {r['denoised_pmd'] * 1e4:.2f} |")
    s = result["speed"]
    lines += ["", f"## Speed (LART, default config; `transfer` of a {s['sizes'][0]['frames']}-frame sequence, "
              f"windows of 3 overlapping by 1; driving N1 = {s['sizes'][0]['n1']})", "",
              f"Measured fp32 matrix-multiply rate on this machine, this run: {s['matmul_gflops']:.0f} GFLOP/s.", "",
              "| N2 | ms per frame | peak memory (MiB) | model GFLOP per frame | achieved GFLOP/s | of matmul rate |",
              "|---|---|---|---|---|---|"]
    for r in s["sizes"]:
        lines.append(f"| {r['n2']:,} | {r['ms_per_frame']:.1f} | {_fmt(r['peak_mib'], 0)} | {r['gflop_per_frame']:.2f} | "
                     f"{r['gflops']:.0f} | {r['gflops'] / s['matmul_gflops']:.0%} |")
    lines.append(f"\nPeak memory is {s['sizes'][0]['memory']}, whole process (torch and the model included).")
    if "memory_fit" in s:
        f = s["memory_fit"]
        lines.append(f"Least-squares fit, peak MiB = {f['a']:.0f} + {f['b'] * 1000:.2f} per 1,000 vertices "
                     f"+ {f['c'] * 1e6:.3f} per 1,000^2: the quadratic term is {f['quadratic_share']:.1%} of the "
                     f"peak at N2 = {f['n2_max']:,}.")
    w = s["window"]
    lines += ["", f"## Settings tried (one window: T = 3, N1 = {w['n1']:,}, N2 = {w['n2']:,}; ms per frame)", "",
              "| setting | ms per frame | note |", "|---|---|---|"]
    for r in s["settings"]:
        lines.append(f"| {r['setting']} | {_fmt(r['ms_per_frame'], 1)} | {r.get('note', '')} |")
    if "dominant_layers" in s:
        d = s["dominant_layers"]
        lines += ["", f"Dominant layers (torch.profiler, same window): matrix multiplies take "
                  f"{d['matmul_time_share']:.0%} of the operator time and run at {_fmt(d['matmul_gflops'], 0)} GFLOP/s, "
                  f"{d['matmul_gflops'] / s['matmul_gflops']:.0%} of the measured matmul rate. "
                  f"Largest operator shares: " + ", ".join(f"{k} {v:.0%}" for k, v in d["ops"].items()) + "."]
    lines.append(f"\nData generation (training triplets, T = 3, one process): {s['data_samples_per_s']:.1f} samples/s.")
    if "training_speed" in result:
        lines += ["", "## Training speed (one step of the shipped recipe, data and model apart)", "",
                  throughput_markdown(result["training_speed"])]
    return "\n".join(lines) + "\n"


def memory_fit(rows: list[dict]) -> dict | None:
    """Fit peak = a + b N2 + c N2^2 and say how much of the largest peak the N2^2 term is."""
    pts = [(r["n2"], r["peak_mib"]) for r in rows if r["peak_mib"] is not None]
    if len(pts) < 4:
        return None
    n, mib = np.array(pts, dtype=float).T
    c, b, a = np.polyfit(n, mib, 2)
    return {"a": float(a), "b": float(b), "c": float(c), "n2_max": int(n.max()),
            "quadratic_share": float(max(c, 0.0) * n.max() ** 2 / mib[n.argmax()])}
