"""Mirror averaging on top of the package's best setting: the choice, then the release figures.

The package's best setting (README) is via rest with the rest driver answering, rigidly refined
and driving-corrected (`--via-rest --rigid --drive-correct`). Mirror averaging (`mirror=True`)
was chosen on the plain model (benchmarks/mirror_average.md) and never tried with it. With
`mirror=True` every model call of that pipeline (bringing the target to rest, the answers, the
transfer onto the driving body) is the average of the model and its mirror image.

The choice, by a rule written here before its run: on seen samples that are not the release's
(seed 1), 128 at 1,200 and 24 at 6,890 target vertices, the best setting with and without
`mirror=True`; the mean over the two resolutions of PMD relative to the best setting alone;
mirroring joins the recommended command if that is below 1 (`--choose`). Face normals are
reported beside it.

`--release` then reports it on the release evaluation's samples (seed 0, 128 per split and 32
onto the 6,890-vertex target): PMD, the paired gain with its 95% bootstrap interval, posed
targets and targets at rest, face normals, each family's ratio to no motion. The unseen split
is reported, never chosen on. `--bodies` scores the bodies that are not the template's own
(`evaluate_bodies`, 32 seen samples each) with it. `--cost` times both (30 SMPL-sized driving
frames onto the 6,890- and 28,000-vertex targets, in turns).

Run: python benchmarks/mirror_best.py --choose, then --release, --bodies, --cost
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.via_rest import REST_DRIVER
# beside this script
from release_pairs import append, body_table, paired, paired_release, paired_tables, setting_rows, turn_times

CHOICE_SAMPLES = {"small": 128, "smpl": 24}
RELEASE_SAMPLES, SMPL_SAMPLES = 128, 32
OUT = Path(__file__).with_suffix(".md")
CHOICE = Path(__file__).with_suffix(".json")
#: the package's best setting (README)
BEST = {"self_correct": True, "via_rest": True, "rigid": True, "drive_correct": True}
SETTINGS = ("best", "best + mirror")


def how(t: dict, driver, setting: str) -> dict:
    """`transfer`'s keywords for a setting, on a sample's tensors `t`."""
    return {**BEST, "rest_driver": driver, "target_faces": t["target_faces"], "driving_faces": t["driving_faces"],
            "mirror": setting == "best + mirror"}


def answerer(model, driver):
    def answers(t, wanted):
        return {s: transfer(model, t["driving"], t["target"], **how(t, driver, s)) for s in wanted}
    return answers


def rows(loaded, split: str, samples: int, resolution: str, seed: int) -> list[dict]:
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=seed, target_resolution=resolution))
    return setting_rows(ds, answerer(*loaded), SETTINGS)


def vertices(resolution: str) -> str:
    return "1,200" if resolution == "small" else "6,890"


def choose() -> None:
    torch.set_num_threads(2)
    start = time.time()
    loaded = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    got = {res: rows(loaded, "seen", n, res, 1) for res, n in CHOICE_SAMPLES.items()}
    means = {res: {k: float(np.mean([r[k] for r in got[res]])) for k in SETTINGS} for res in got}
    normals = {res: {k: float(np.mean([r[f"normals {k}"] for r in got[res]])) for k in SETTINGS} for res in got}
    score = float(np.mean([means[res]["best + mirror"] / means[res]["best"] for res in means]))
    chosen = "best + mirror" if score < 1 else "best"
    lines = [f"| {k} | " + " | ".join(f"{means[res][k] * 1e4:.3f} ({normals[res][k]:.2f} deg)" for res in means)
             + f" | {score if k != 'best' else 1:.3f}{' (chosen)' if k == chosen else ''} |" for k in SETTINGS]
    text = ["# Mirror averaging on top of the best setting: the choice, then the release figures", "",
            "`benchmarks/mirror_best.py` (its docstring states the rule). PMD x 1e-4.", "",
            "## The choice", "",
            f"`python benchmarks/mirror_best.py --choose`; torch {torch.__version__}, {torch.get_num_threads()} "
            f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. The human's seen split, samples of seed 1 "
            "(not the release's): " + ", ".join(f"{n} at {vertices(res)} target vertices" for res, n in CHOICE_SAMPLES.items())
            + ". Best: `--via-rest --rigid --drive-correct` (rest driver answering). Relative: PMD over the best "
            "setting's, mean over the resolutions; face-normal error in brackets.", "",
            "| setting | " + " | ".join(f"PMD at {vertices(res)}" for res in means) + " | relative |",
            "|---" * (len(means) + 2) + "|", *lines, ""]
    CHOICE.write_text(json.dumps({"chosen": chosen, "score": score, "means": means, "normals": normals}, indent=1) + "\n")
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


def release() -> None:
    torch.set_num_threads(2)
    start = time.time()
    if json.loads(CHOICE.read_text())["chosen"] != "best + mirror":
        print("the choice was the best setting alone: nothing to release")
        return
    loaded = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    summary, families, _ = paired_release(
        (("seen", RELEASE_SAMPLES, "small"), ("unseen", RELEASE_SAMPLES, "small"), ("seen", SMPL_SAMPLES, "smpl")),
        lambda split, samples, resolution: paired(rows(loaded, split, samples, resolution, 0), *SETTINGS))
    append(OUT, ["## Release: the best setting, mirror-averaged", "",
                 f"`python benchmarks/mirror_best.py --release`; {cpu_model()}, {(time.time() - start) / 60:.1f} min. "
                 "The release evaluation's samples (seed 0); before: the best setting, choice: the same with "
                 "`mirror=True`. Gain: before - choice, its 95% bootstrap interval, samples better.", "",
                 *paired_tables(summary, families)])


def bodies(threads: int = 2) -> None:
    from lart_mini.pipeline.release import evaluate_bodies

    torch.set_num_threads(threads)
    start = time.time()
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    got = evaluate_bodies(model, samples=32, rest_driver=driver, mirror=True, **BEST)
    append(OUT, ["## Bodies that are not the template's own, the best setting mirror-averaged", "",
                 f"`python benchmarks/mirror_best.py --bodies`; {cpu_model()}, {threads} threads, "
                 f"{(time.time() - start) / 60:.1f} min. "
                 "`evaluate_bodies` (32 seen samples each, seed 0) with `mirror=True` on top of the best setting; "
                 "the same without it: benchmarks/drive_correct.md.", "",
                 *body_table(got)])


def cost() -> None:
    torch.set_num_threads(2)
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    got = turn_times(model, lambda s: {k: how(TripletDataset.tensors(s), driver, k) for k in SETTINGS})
    lines = [f"| {n:,} | {ms['best']:.1f} | {ms['best + mirror']:.1f} | x{ms['best + mirror'] / ms['best']:.2f} |"
             for n, ms in got]
    append(OUT, ["## What it costs", "",
                 f"`python benchmarks/mirror_best.py --cost`; torch {torch.__version__}, 2 threads, {cpu_model()}. "
                 "ms per output frame of `transfer`, 30 SMPL-sized (6,890-vertex) driving frames onto a posed target "
                 "(the seen split's sample 0), both settings timed in turns, medians of 3 rounds.", "",
                 "| N2 | best | best + mirror | ratio |", "|---|---|---|---|", *lines, ""])


if __name__ == "__main__":
    plain = {"--choose": choose, "--release": release, "--cost": cost}  # the flags that take no argument
    if sys.argv[1:2] == ["--bodies"]:
        bodies(*map(int, sys.argv[2:3]))
    elif len(sys.argv) == 2 and sys.argv[1] in plain:
        plain[sys.argv[1]]()
    else:
        sys.exit("usage: python benchmarks/mirror_best.py --choose | --release | --bodies [THREADS] | --cost")
