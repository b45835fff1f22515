"""The rest driver fine-tuned with milder exploring motions: the choice, then the best setting's release figures.

`rest_driver_small` answers every output of the package's best setting (`--via-rest --rigid
--drive-correct --mirror`: lart_small brings the target to rest, the driver drives that estimate
and the target itself). It was fine-tuned from lart_small before `explore_mild` existed, with
exploring motions at full reach only. Fine-tuning lart_small with three in four exploring
motions scaled towards rest (benchmarks/explore_mild.md) moved its plain figures most (unseen
17.49 -> 12.71), the best setting's least (seen 3.59 -> 3.50). The candidate
(configs/rest_driver_small.json once shipped): rest_driver_small fine-tuned 4,000 steps x 4
with explore_mild 0.75, its recipe otherwise (targets at rest only), lr 1e-4.

The choice, by a rule written here before the run ended (`--choose CANDIDATE`): on seen samples
that are not the release's (seed 1), 128 at 1,200 and 24 at 6,890 target vertices, the best
setting with the shipped lart_small and either driver answering; the candidate ships if the
mean over the two resolutions of its PMD relative to rest_driver_small's is below 1. Face normals
are reported beside it. (It ran before the candidate shipped: the rest_driver_small it names is
now rest_driver_small_v3, and lart_small was the one shipped after its third explore_mild pass.)

The second pass (session 32's candidate: the shipped rest driver, itself the first pass, fine-tuned
again 4,000 steps x 4 with explore_mild 0.75, lr 1e-4, seed 31) is chosen by the same rule on the
same samples against the shipped driver it started from, and written to `--out
benchmarks/rest_driver_mild2.md` so the first pass's record stays as it was. It shipped; the third
pass (the shipped driver fine-tuned again 3,000 steps x 4, explore_mild 0.75, lr 1e-4, seed 32)
is chosen by the same rule against the driver it starts from, into `--out
benchmarks/rest_driver_mild3.md`.

`--release` then scores the shipped lart_small and the shipped rest driver with the best setting
on the release evaluation's samples (seed 0; `explore_mild.human`, written to this file): PMD with
its 95% bootstrap interval, posed targets and targets at rest, face normals, each family's ratio
to no motion. The unseen split is reported, never chosen on.

Run: python benchmarks/rest_driver_mild.py --choose runs/s31/rest_mild/last.pt [THREADS], then --release [THREADS];
the second pass: --choose runs/s32/rest_mild2/last.pt 1 --out benchmarks/rest_driver_mild2.md, then --release 1 --out ...;
the third: --choose runs/s32/rest_mild3/last.pt 1 --out benchmarks/rest_driver_mild3.md, then --release 1 --out ...
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.via_rest import REST_DRIVER
# beside this script
from explore_mild import BEST, human
from mirror_best import vertices
from release_pairs import setting_rows

CHOICE_SAMPLES = {"small": 128, "smpl": 24}
OUT = Path(__file__).resolve().with_suffix(".md")
SETTINGS = ("rest_driver_small", "candidate")


def choose(candidate: str, threads: int = 2, out: Path = OUT) -> None:
    """The rule above; the table to `out`, the figures to `out` with .json."""
    torch.set_num_threads(threads)
    start = time.time()
    model = load_pretrained("lart_small")
    drivers = {"rest_driver_small": load_pretrained(REST_DRIVER), "candidate": load_model(Path(candidate))[0]}

    def answers(t, wanted):
        return {s: transfer(model, t["driving"], t["target"], rest_driver=drivers[s], target_faces=t["target_faces"],
                            driving_faces=t["driving_faces"], **BEST) for s in wanted}

    got = {}
    for res, n in CHOICE_SAMPLES.items():
        ds = TripletDataset(TripletConfig(split="seen", frames=3, length=n, seed=1, target_resolution=res))
        got[res] = setting_rows(ds, answers, SETTINGS)
        print(res, {k: float(np.mean([r[k] for r in got[res]])) * 1e4 for k in SETTINGS}, flush=True)
    means = {res: {k: float(np.mean([r[k] for r in got[res]])) for k in SETTINGS} for res in got}
    normals = {res: {k: float(np.mean([r[f"normals {k}"] for r in got[res]])) for k in SETTINGS} for res in got}
    better = {res: int(sum(r["candidate"] < r["rest_driver_small"] for r in got[res])) for res in got}
    score = float(np.mean([means[res]["candidate"] / means[res]["rest_driver_small"] for res in means]))
    chosen = "candidate" if score < 1 else "rest_driver_small"
    lines = [f"| {k} | " + " | ".join(f"{means[res][k] * 1e4:.3f} ({normals[res][k]:.2f} deg)" for res in means)
             + f" | {score if k == 'candidate' else 1:.3f}{' (chosen)' if k == chosen else ''} |" for k in SETTINGS]
    out.with_suffix(".json").write_text(json.dumps({"candidate": candidate, "chosen": chosen, "score": score,
                                                    "means": means, "normals": normals, "better": better},
                                                   indent=1) + "\n")
    text = ["# The rest driver fine-tuned with milder exploring motions", "",
            "`benchmarks/rest_driver_mild.py` (its docstring states the rule). PMD x 1e-4.", "",
            "## The choice", "",
            f"`python benchmarks/rest_driver_mild.py --choose {candidate}{out_flag(out)}`; torch {torch.__version__}, {threads} "
            f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. The human's seen split, samples of seed 1 "
            "(not the release's): " + ", ".join(f"{n} at {vertices(res)} target vertices" for res, n in CHOICE_SAMPLES.items())
            + ". The best setting (`--via-rest --rigid --drive-correct --mirror`) with the shipped lart_small, either "
            "driver answering. Relative: the candidate's PMD over rest_driver_small's, mean over the resolutions; "
            "face-normal error in brackets.", "",
            "| driver | " + " | ".join(f"PMD at {vertices(res)}" for res in means) + " | relative |",
            "|---" * (len(means) + 2) + "|", *lines, "",
            "The candidate is better on " + ", ".join(f"{better[res]} of {CHOICE_SAMPLES[res]} at {vertices(res)}"
                                                      for res in means) + f". Chosen: **{chosen}**.", ""]
    out.write_text("\n".join(text) + "\n")
    print("\n".join(text))


def release(threads: int = 2, out: Path = OUT) -> None:
    human(out, f"`python benchmarks/rest_driver_mild.py --release{out_flag(out)}`", "## Release: the shipped "
          "lart_small and rest driver with the best setting", threads)


def out_flag(out: Path) -> str:
    """The `--out` part of the command a record names: empty for this script's own file, else the
    path from the repository root (relpath, so a file outside it does not fail after the run)."""
    return "" if out == OUT else f" --out {os.path.relpath(out, OUT.parent.parent)}"


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="The rest driver with milder exploring motions: choice, release.")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--choose", metavar="CANDIDATE", help="a candidate driver's checkpoint")
    what.add_argument("--release", action="store_true")
    parser.add_argument("threads", type=int, nargs="?", default=2)
    parser.add_argument("--out", type=Path, default=OUT, help="the record to write (FILE.md, its .json beside it)")
    args = parser.parse_args()
    if args.out.suffix != ".md":
        parser.error(f"--out must name a .md file, not {args.out}")
    out = args.out.resolve()
    if args.choose:
        choose(args.choose, args.threads, out)
    else:
        release(args.threads, out)
