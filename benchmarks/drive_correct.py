"""Driving correction: the choice of its share, then the release figures.

`lart_mini.pipeline.drive_correct`: the package's whole answer (self-corrected, via rest,
rest_driver_small answering, rigidly refined) is first computed onto the driving body itself
(its first frame); the driving sequence plus a share beta of that answer's error is what
the model is then fed. Every score below is the package's own `transfer`.

The choice, by a rule written here before its run ended, on seen samples that are not the
release's (seed 1): beta of 0 (the package's setting), 0.25, 0.5 and 0.75; the mean over
1,200 (128 samples) and 6,890 (24) target vertices of PMD relative to beta 0; the lowest
wins, and beta 0 stays unless another is below 1 (`--choose`). The error onto the driving
body is computed once per sample and shared by every beta.

`--release` then reports the choice against beta 0 on the release evaluation's samples
(seed 0, 128 per split, and 32 onto the 6,890-vertex target): PMD, the paired gain with its
95% bootstrap interval, posed targets and targets at rest, face normals, each family's ratio
to no motion, through `transfer(drive_correct=True)` (whose share is `drive_correct.BETA`).
The unseen split and the release figures are reported, never chosen on.

`--bodies` scores the bodies that are not the template's own (`evaluate_bodies`, 32 seen samples
each) with the correction; `--cost` times it (30 SMPL-sized driving frames onto the 6,890- and
28,000-vertex targets, plain, the package's setting and the same corrected, in turns). `--domain
quadruped|hand` asks the same question of the other domains with their plain transfer (their best:
benchmarks/rigid_other_domains.md, the quadruped's rest driver lost): beta 0 against
`drive_correct.BETA` on 128 seed-1 seen samples (the rule: the correction is recommended for the
domain if its PMD there is below beta 0's), then, reported either way, the release evaluation's
samples (seed 0, 128 per split) with each family's ratio to no motion.

`--domain quadruped --via-rest` puts the correction on top of via rest (self-corrected, the answer
not refined) instead: on 64 seed-1 seen samples of the quadruped (a first look, by the same rule:
the lowest seen PMD) plain 3.541, via rest rigidly refined 3.623, the same driving-corrected 3.616,
via rest unrefined and driving-corrected 3.489 (`drive_correct_looks.py`).

Run: python benchmarks/drive_correct.py --choose, then --release, --bodies, --cost,
     --domain quadruped, --domain hand, --domain quadruped --via-rest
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
from lart_mini.pipeline.drive_correct import BETA, drive_error
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.via_rest import REST_DRIVER
# beside this script
from release_pairs import (append, body_table, family_rows, paired, paired_release, paired_tables, setting_rows,
                           summary_row, turn_times)

CHOICE_SAMPLES = {"small": 128, "smpl": 24}
RELEASE_SAMPLES, SMPL_SAMPLES = 128, 32
BETAS = (0.0, 0.25, 0.5, 0.75)
OUT = Path(__file__).with_suffix(".md")
CHOICE = Path(__file__).with_suffix(".json")
#: the package's best setting (README): via rest with the rest driver answering, rigidly refined
FULL = {"self_correct": True, "via_rest": True, "rigid": True}


def label(beta: float) -> str:
    return f"beta {beta:g}"


def answerer(model, driver):
    """answers(tensors, settings) -> {setting: (T, N2, 3)} for `release_pairs.setting_rows`: "beta b"
    feeds `transfer` the driving sequence plus b times its error onto the driving body, computed once;
    "drive_correct" is `transfer(drive_correct=True)` itself."""
    def answers(t, wanted):
        d, tg = t["driving"], t["target"]

        def run(driving, target, faces):  # the package's whole answer, batch of one
            return transfer(model, driving, target, target_faces=faces, rest_driver=driver, **FULL)

        error = None
        out = {}
        for name in wanted:
            if name == "drive_correct":
                out[name] = transfer(model, d, tg, target_faces=t["target_faces"], rest_driver=driver,
                                     drive_correct=True, driving_faces=t["driving_faces"], **FULL)
                continue
            beta = float(name.split()[1])
            if beta and error is None:
                error = drive_error(lambda dr, tr, _: run(dr[0], tr[0], t["driving_faces"])[None], d[None])[0]
            out[name] = run(d if beta == 0 else d + beta * error, tg, t["target_faces"])
        return out
    return answers


def rows(loaded, split: str, samples: int, resolution: str, seed: int, wanted) -> list[dict]:
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=seed, target_resolution=resolution))
    return setting_rows(ds, answerer(*loaded), wanted)


def choose() -> None:
    torch.set_num_threads(2)
    start = time.time()
    loaded = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    names = [label(b) for b in BETAS]
    got = {res: rows(loaded, "seen", n, res, 1, names) for res, n in CHOICE_SAMPLES.items()}
    means = {res: {k: float(np.mean([r[k] for r in got[res]])) for k in names} for res in got}
    before = label(0)
    score = {k: float(np.mean([means[res][k] / means[res][before] for res in means])) for k in names}
    best = min(score, key=score.get)
    chosen = best if score[best] < 1 else before
    cols = " | ".join(f"PMD at {'1,200' if res == 'small' else '6,890'}" for res in means)
    normals = {res: {k: float(np.mean([r[f'normals {k}'] for r in got[res]])) for k in names} for res in got}
    lines = [f"| {k} | " + " | ".join(f"{means[res][k] * 1e4:.3f} ({normals[res][k]:.1f} deg)" for res in means)
             + f" | {score[k]:.3f}{' (chosen)' if k == chosen else ''} |" for k in names]
    text = ["# Driving correction: its share, then the release figures", "",
            "`benchmarks/drive_correct.py` (its docstring states the rule). PMD x 1e-4.", "",
            "## The choice", "",
            f"`python benchmarks/drive_correct.py --choose`; torch {torch.__version__}, {torch.get_num_threads()} "
            f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. The human's seen split, samples of seed 1 "
            "(not the release's): " + ", ".join(f"{n} at {'1,200' if res == 'small' else '6,890'} target vertices"
                                                for res, n in CHOICE_SAMPLES.items())
            + ". Relative: PMD over beta 0 (the package's setting), mean over the resolutions; face-normal "
            "error in brackets.", "",
            f"| setting | {cols} | relative |", "|---" * (len(means) + 2) + "|", *lines, ""]
    CHOICE.write_text(json.dumps({"chosen": chosen, "score": score, "means": means}, indent=1) + "\n")
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


def release() -> None:
    torch.set_num_threads(2)
    start = time.time()
    chosen = json.loads(CHOICE.read_text())["chosen"]
    if chosen == label(0):
        print("the choice was beta 0: nothing to release")
        return
    if float(chosen.split()[1]) != BETA:
        raise SystemExit(f"the choice is {chosen}, drive_correct.BETA is {BETA}: set it first")
    loaded = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    before, after = label(0), "drive_correct"
    summary, families, _ = paired_release(
        (("seen", RELEASE_SAMPLES, "small"), ("unseen", RELEASE_SAMPLES, "small"), ("seen", SMPL_SAMPLES, "smpl")),
        lambda split, samples, resolution: paired(rows(loaded, split, samples, resolution, 0, [before, after]),
                                                  before, after))
    append(OUT, ["## Release: driving correction against the package's setting", "",
                 f"`python benchmarks/drive_correct.py --release`; {cpu_model()}, {(time.time() - start) / 60:.1f} min. "
                 f"The release evaluation's samples (seed 0); before: the package's setting, choice: the same with "
                 f"`drive_correct=True` (beta {BETA:g}). Gain: before - choice, its 95% bootstrap interval, samples better.",
                 "", *paired_tables(summary, families)])


def bodies() -> None:
    from lart_mini.pipeline.release import evaluate_bodies

    torch.set_num_threads(2)
    start = time.time()
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    got = evaluate_bodies(model, samples=32, rest_driver=driver, drive_correct=True, **FULL)
    append(OUT, ["## Bodies that are not the template's own, driving-corrected", "",
                 f"`python benchmarks/drive_correct.py --bodies`; {cpu_model()}, {(time.time() - start) / 60:.1f} min. "
                 "`evaluate_bodies` (32 seen samples each, seed 0), the package's setting with `drive_correct=True`; "
                 "the same without it: benchmarks/rest_driver_v2.md.", "",
                 *body_table(got)])


def cost() -> None:
    torch.set_num_threads(2)
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    got = turn_times(model, lambda s: {
        "plain": {}, "package": {**FULL, "target_faces": s.target_faces, "rest_driver": driver},
        "corrected": {**FULL, "target_faces": s.target_faces, "rest_driver": driver, "drive_correct": True,
                      "driving_faces": s.driving_faces}})
    lines = [f"| {n:,} | {ms['plain']:.1f} | {ms['package']:.1f} | {ms['corrected']:.1f} "
             f"| x{ms['corrected'] / ms['package']:.2f} | x{ms['corrected'] / ms['plain']:.2f} |" for n, ms in got]
    text = ["## What it costs", "",
            f"`python benchmarks/drive_correct.py --cost`; torch {torch.__version__}, 2 threads, {cpu_model()}. "
            "ms per output frame of `transfer`, 30 SMPL-sized (6,890-vertex) driving frames onto a posed target "
            "(the seen split's sample 0), the three settings timed in turns, medians of 3 rounds.", "",
            "| N2 | plain | package's setting | driving-corrected | of the package's | of plain |",
            "|---|---|---|---|---|---|", *lines, ""]
    append(OUT, text)


def other_domain(name: str, via: bool = False) -> None:
    from data_gen.domains import domain as domain_named
    from lart_mini.pipeline.via_rest import rest_body

    torch.set_num_threads(2)
    start = time.time()
    model, scale = load_pretrained(f"{name}_small"), domain_named(name).scale
    # --via-rest: the corrected setting brings the target to rest first as well (self-corrected,
    # the answer not refined: the quadruped's best via rest, benchmarks/rest_driver_v2.md)
    how = {"self_correct": True, "via_rest": True, "rest": rest_body(name)} if via else {}

    def answers(t, wanted):
        out = {}
        for setting in wanted:
            on = setting == "drive_correct"
            extra = {**how, "target_faces": t["target_faces"], "driving_faces": t["driving_faces"]} if on and via else {}
            out[setting] = transfer(model, t["driving"], t["target"], scale=scale, drive_correct=on, **extra)
        return out

    def scored(split, seed):
        ds = TripletDataset(TripletConfig(split=split, frames=3, length=RELEASE_SAMPLES, seed=seed, domain=name))
        return paired(setting_rows(ds, answers, ["plain", "drive_correct"]), "plain", "drive_correct")

    choice = scored("seen", 1)
    ratio = float(np.mean([r["chosen"] for r in choice]) / np.mean([r["before"] for r in choice]))
    summary, families = [summary_row("seen, seed 1 (the choice)", choice)], []
    for split in ("seen", "unseen"):
        both = scored(split, 0)
        summary.append(summary_row(split, both))
        families += family_rows(split, both, ("before", "chosen"))
        print(summary[-1], flush=True)
    setting = "via rest (self-corrected, not refined), driving-corrected" if via else "driving-corrected"
    text = [f"## The {name}: plain transfer against {setting}", "",
            f"`python benchmarks/drive_correct.py --domain {name}{' --via-rest' if via else ''}`; {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. "
            f"{name}_small, plain against {setting} (beta {BETA:g}). The choice: seed-1 seen samples, "
            f"driving-corrected / plain = {ratio:.3f}: {'recommended' if ratio < 1 else 'not recommended'} for the {name}. "
            "Then the release evaluation's samples (seed 0). Gain: plain - corrected, its 95% bootstrap interval, "
            "samples better.", "",
            "| split | samples | plain | corrected | gain | posed | at rest | normals (deg) |",
            "|---|---|---|---|---|---|---|---|", *summary, "",
            "| family | samples | plain / no motion | corrected / no motion |", "|---|---|---|---|", *families, ""]
    append(OUT, text)


if __name__ == "__main__":
    if sys.argv[1] == "--domain":
        other_domain(sys.argv[2], "--via-rest" in sys.argv[3:])
    else:
        {"--choose": choose, "--release": release, "--bodies": bodies, "--cost": cost}[sys.argv[1]]()
