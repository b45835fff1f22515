"""Averaging the last checkpoints of the shipped chain: PMD on seen samples the release never scores.

Each shipped fine-tune starts from the one before, so the chain's checkpoints are points of
one long training path; `init_mix` averages a fine-tune with its start and has bought more
than the fine-tunes themselves lately (benchmarks/init_mix.md). This asks whether a longer
average helps: the uniform mean of the weights of the last K checkpoints of
`lineage("lart_small")` (K = 1 is the shipped model), for K in a grid fixed before the run,
scored like init_mix on the **seen split drawn with seed 1** (the release scores seed 0;
the unseen split is never looked at). A study, not a release: nothing is shipped from it.

Run: python benchmarks/lineage_soup.py [--samples 128]    Writes benchmarks/lineage_soup.md.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.checkpoint import checkpoint_path, load_model, read_checkpoint
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.run_config import lineage

from init_mix import SEED, per_sample_pmd  # benchmarks/init_mix.py, beside this script

GRID = (1, 2, 3, 4, 6)   # fixed before the run (session 20)


def soup(names: list[str]):
    """A model whose floating-point weights are the uniform mean of checkpoints `names` (same network)."""
    model, _ = load_model(checkpoint_path(f"{names[0]}.pt"))
    total = {k: v.clone() for k, v in model.state_dict().items()}
    for name in names[1:]:
        other = read_checkpoint(checkpoint_path(f"{name}.pt"))["model"]
        for k, v in total.items():
            if v.is_floating_point():
                v += other[k].to(v.dtype)
    model.load_state_dict({k: v / len(names) if v.is_floating_point() else v for k, v in total.items()})
    return model.eval()


def main(samples: int) -> str:
    start = time.perf_counter()
    chain = lineage("lart_small")[::-1]          # newest first
    scores = {k: per_sample_pmd(soup(chain[:k]), samples) for k in GRID}
    best = min(GRID, key=lambda k: scores[k].mean())
    lines = ["# Averaging the last K checkpoints of the chain", "",
             f"Written by `python benchmarks/lineage_soup.py --samples {samples}`; seen split, seed {SEED}, "
             f"{samples} samples; {cpu_model()}, {torch.get_num_threads()} threads, "
             f"{(time.perf_counter() - start) / 60:.1f} min. PMD x 1e-4. Gain: the shipped model's PMD (K = 1) "
             f"minus the average's, per sample, mean [95% bootstrap interval].", "",
             "| K | checkpoints averaged | PMD [95% CI] | gain over K = 1 [95% CI] | samples better |",
             "|---|---|---|---|---|"]
    for k in GRID:
        s = scores[k] * 1e4
        lo, hi = bootstrap_ci(s)
        gain = (scores[1] - scores[k]) * 1e4
        glo, ghi = bootstrap_ci(gain)
        names = ", ".join(f"`{n}`" for n in chain[:k])
        lines.append(f"| {k} | {names} | {s.mean():.3f} [{lo:.2f}, {hi:.2f}] | {gain.mean():+.3f} "
                     f"[{glo:+.2f}, {ghi:+.2f}] | {int((gain > 0).sum())} of {samples} |")
    lines += ["", f"Argmin of the mean: **K = {best}**."]
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=128)
    args = parser.parse_args()
    torch.set_num_threads(2)
    text = main(args.samples)
    print(text)
    Path(__file__).with_name("lineage_soup.md").write_text(text + "\n")
