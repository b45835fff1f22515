"""Choosing a fine-tune's init_mix: PMD of the mixed weights on seen samples the release never scores.

A fine-tune's released weights may be (1 - w) x its trained weights + w x the ones it started
from (`TrainConfig.init_mix`, weight-space averaging as in WiSE-FT). This scores each w of a
grid fixed before the run on the **seen split drawn with seed 1**: held-out bodies and seen
motion families, as in the release evaluation, but other samples than its seed-0 ones, so
the release's seen figure is not the one the choice was made on. The unseen split is never
looked at. The chosen w is the grid's argmin of mean PMD; the script reports each w's mean,
its 95% bootstrap interval, and the paired difference to w = 0 sample by sample, and the
same for the start itself (init_from): the fine-tune ships only if the chosen w beats it.
The samples are of the run's own domain (its train config's).

Run: python benchmarks/init_mix.py RUN_FOLDER [--samples 128]
     (RUN_FOLDER holds the fine-tune's last.pt; its config's init_from is the other point).
Writes benchmarks/init_mix.md, or --out PATH (a study's run).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.weight_mix import released_model, run_start

# 0 / 0.25 / 0.5 was fixed before the session-15 fine-tune ran; 0.75 was added after the
# session-19 one chose 0.5, the grid's edge, and before the next fine-tune runs
GRID = (0.0, 0.25, 0.5, 0.75)
SEED = 1                  # the release evaluation draws seed 0


def per_sample_pmd(model, samples: int, batch_size: int = 8, domain: str = "human") -> np.ndarray:
    """PMD (m^2) of `model` on each of the first `samples` seen samples of seed SEED of `domain`."""
    return config_pmd(model, TripletConfig(split="seen", frames=3, length=samples, seed=SEED, domain=domain), batch_size)


@torch.no_grad()
def config_pmd(model, config: TripletConfig, batch_size: int = 8) -> np.ndarray:
    """(S,) PMD (m^2) of `model`, one forward pass, on each sample of `config`."""
    ds, out = TripletDataset(config), []
    for start in range(0, len(ds), batch_size):
        items = [TripletDataset.tensors(ds.triplet(i)) for i in range(start, min(start + batch_size, len(ds)))]
        driving = torch.stack([it["driving"] for it in items])
        target = torch.stack([it["target"] for it in items])
        pred = model(driving, target)
        out += [float(pmd(pred[b], it["ground_truth"])) for b, it in enumerate(items)]
    return np.array(out)


def score_cells(score: np.ndarray, base: np.ndarray) -> str:
    """One setting's table cells: mean PMD x 1e-4 [95% CI] | paired gain over `base` [95% CI] | samples better |.

    score, base: (S,) per-sample PMD (m^2) of this setting and of the one it is compared with,
    on the same samples.
    """
    s = score * 1e4
    lo, hi = bootstrap_ci(s)
    gain = (base - score) * 1e4
    glo, ghi = bootstrap_ci(gain)
    return (f"{s.mean():.3f} [{lo:.2f}, {hi:.2f}] | {gain.mean():+.3f} [{glo:+.2f}, {ghi:+.2f}] "
            f"| {int((gain > 0).sum())} of {len(score)} |")


def main(run: Path, samples: int) -> str:
    scores = {}
    for w in GRID:
        model, saved, tc = released_model(run / "last.pt", w)
        scores[w] = per_sample_pmd(model, samples, domain=tc.domain)
    start, _ = load_model(run_start(tc.init_from, saved["metrics"].get("init_from_sha256")))
    scores["start"] = per_sample_pmd(start.eval(), samples, domain=tc.domain)
    best = min(GRID, key=lambda w: scores[w].mean())
    lines = [f"Run `{run}` (step {saved['step']}), mixed with its init_from `{tc.init_from}`; "
             f"seen split, seed {SEED}, {samples} samples; {cpu_model()}, {torch.get_num_threads()} threads.", "",
             "| init_mix w | PMD x 1e-4 [95% CI] | paired gain over w = 0 [95% CI] | samples better |",
             "|---|---|---|---|"]
    for w in GRID:
        lines.append(f"| {w} | {score_cells(scores[w], scores[0.0])}")
    lines.append(f"| the start, {tc.init_from} | {score_cells(scores['start'], scores[0.0])}")
    ships = scores[best].mean() < scores["start"].mean()
    lines += ["", f"Chosen (argmin of the mean): **init_mix = {best}**; "
              + ("it beats the start: the fine-tune ships." if ships else "it does not beat the start: the start stays.")]
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--samples", type=int, default=128)
    parser.add_argument("--out", type=Path, default=Path(__file__).with_suffix(".md"),
                        help="where the table goes (default benchmarks/init_mix.md, the shipped run's)")
    args = parser.parse_args()
    text = main(args.run, args.samples)
    args.out.write_text("# Choosing init_mix for the shipped fine-tune\n\nWritten by "
                   f"`python benchmarks/init_mix.py {args.run} --samples {args.samples}`.\n\n" + text + "\n")
    print(text)
