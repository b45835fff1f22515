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
from lart_mini.pipeline.run_config import lineage
from lart_mini.pipeline.weight_mix import mix_weights

from init_mix import SEED, per_sample_pmd, score_cells  # benchmarks/init_mix.py, beside this script

GRID = (1, 2, 3, 4, 6)   # fixed before the run (session 20)


def soup(names: list[str]):
    """A model whose floating-point weights are the uniform mean of checkpoints `names` (same network)."""
    model, _ = load_model(checkpoint_path(f"{names[0]}.pt"))
    # a running mean: after the i-th checkpoint mixed in at 1/i the weights are the mean of the first i
    for i, name in enumerate(names[1:], start=2):
        mix_weights(model, read_checkpoint(checkpoint_path(f"{name}.pt"))["model"], 1 / i)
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
        names = ", ".join(f"`{n}`" for n in chain[:k])
        lines.append(f"| {k} | {names} | {score_cells(scores[k], scores[1])}")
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
