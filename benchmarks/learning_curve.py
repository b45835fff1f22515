"""The shipped lart_small's learning curve: release PMD against the training steps behind it.

Follows the shipped checkpoint's lineage (`run_config.lineage`: each run config's `init_from`
names the run it fine-tunes), reads each checkpoint's step count, its release evaluation (128
samples per split) and the settings its config trained it with, and fits PMD = a * steps^-b
on the seen and on the unseen split (least squares in log-log). The fit then says how many
steps x 4 samples the issue's targets (seen 3.0, unseen 10.0 x 1e-4) and the paper's DFAUST
figures (0.41 / 1.80) would take if the curve held, which it need not: the points are
fine-tunes that each restart the learning-rate schedule, and a power law fitted to a few of
them is a rough guide, not a forecast.

Run: python benchmarks/learning_curve.py  (writes benchmarks/learning_curve.md)
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lart_mini.pipeline.checkpoint import read_checkpoint, shipped
from lart_mini.pipeline.run_config import CONFIGS, lineage, load_run_config

TARGETS = {"seen": (3.0, 0.41), "unseen": (10.0, 1.80)}  # (issue target, paper) x 1e-4


def main(name: str = "lart_small") -> str:
    rows, total, hours = [], 0, 0.0
    for run in lineage(name):
        payload = read_checkpoint(shipped(run))
        total += payload["step"]
        ev = json.loads(shipped(run).with_suffix(".eval.json").read_text())
        hours += (ev.get("elapsed_s") or 0.0) / 3600
        pmd = {r["split"]: r["pmd"] * 1e4 for r in ev["results"]}
        bow = next(r["families"]["bow"] for r in ev["results"] if r["split"] == "unseen")
        train = load_run_config(CONFIGS / f"{run}.json")[1]
        # the recipe: what the run was trained with, so the chain's changes read off one table
        recipe = (f"{train.lr:g}", f"{1 - train.target_rest_prob:.2f}", f"{train.explore_mild:g}" if train.explore_mild else "-",
                  train.seed, f"{train.init_mix:g}" if train.init_mix else "-")
        rows.append((run, payload["step"], total, hours, pmd["seen"], pmd["unseen"],
                     bow["pmd"] / bow["no_motion_pmd"], recipe,
                     f" of {train.steps:,}" if payload["step"] < train.steps else ""))
    steps = np.array([r[2] for r in rows], dtype=float)
    lines = ["| checkpoint | its steps x 4 | lr | posed targets | explore_mild | seed | init_mix | steps x 4 in all "
             "| CPU-hours in all | seen | unseen | bow, of no motion |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| `{r[0]}` | {r[1]:,}{r[8]} | {' | '.join(map(str, r[7]))} | {r[2]:,} | {r[3]:.2f} "
              f"| {r[4]:.2f} | {r[5]:.2f} | {r[6]:.3f} |" for r in rows]
    lines += ["", "| split | fit PMD = a steps^-b | steps x 4 for the target | for the paper's figure |",
              "|---|---|---|---|"]
    for col, split in ((4, "seen"), (5, "unseen")):
        pmd = np.array([r[col] for r in rows])
        slope, intercept = np.polyfit(np.log(steps), np.log(pmd), 1)
        a, b = float(np.exp(intercept)), float(-slope)
        need = [(np.log(a) - np.log(goal)) / b for goal in TARGETS[split]]
        lines.append(f"| {split} | a = {a:.0f}, b = {b:.2f} | {np.exp(need[0]):,.0f} (PMD {TARGETS[split][0]}) "
                     f"| {np.exp(need[1]):,.0f} (PMD {TARGETS[split][1]}) |")
    return "\n".join(lines)


if __name__ == "__main__":
    text = main()
    out = Path(__file__).with_suffix(".md")
    out.write_text("# lart_small's learning curve\n\nWritten by `python benchmarks/learning_curve.py` "
                   "(PMD x 1e-4, release evaluation, 128 samples per split). Each row is one run of the "
                   "chain, trained from scratch (the first) or as a fine-tune of the row above, on "
                   "fresh samples (its seed), with the settings shown: the learning rate, the share "
                   "of targets standing in a pose of their own rather than at rest, the share of "
                   "exploring motions scaled towards rest (`explore_mild`), and the share of "
                   "the start's weights mixed back into the release (`init_mix`); \"4,700 of 5,500\" "
                   "is a run stopped early for time (`stop_at`).\n\n" + text + "\n")
    print(text)
