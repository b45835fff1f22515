"""Milder exploring motions (`explore_mild`): the shipped models' best settings after the fine-tunes that used them.

Session 30 fine-tuned the shipped human and quadruped models twice each with three in four
exploring motions scaled towards rest by a random factor (`TripletConfig.explore_mild`,
data_gen.explore) and shipped each fine-tune by the fine-tunes' rule, fixed before the runs (`benchmarks/init_mix.py`:
the argmin of the init_mix grid on 128 seed-1 seen samples must beat the start on them; the
tables are in explore_mild.md). This scores the shipped models with each domain's best
setting on the release evaluation's samples (seed 0, 128 per split):

- `--human`: `--via-rest --rigid --drive-correct --mirror` with the rest driver (the README's
  best), also onto the 6,890-vertex target (32 samples). Per split: PMD with its 95% bootstrap
  interval, posed targets and targets at rest, face normals, each family's ratio to no motion.
  The model shipped before these fine-tunes (lart_small_v17) was scored with the same setting
  on the same samples in benchmarks/mirror_best.md (not rerun here: a quarter of an hour more
  of the 2-core CPU).
- `--quadruped`: via rest (self-corrected, the answer not refined), driving-corrected (the
  quadruped's best, benchmarks/drive_correct.md), the shipped model against the one shipped
  before these fine-tunes (`quadruped_small_v6`), paired.

The bodies that are not the template's own, with the human's best setting, are
`python benchmarks/mirror_best.py --bodies` (it scores whichever lart_small ships with that
setting; not rerun with this one).

The unseen split is reported, never chosen on.

Run: python benchmarks/explore_mild.py --human, then --quadruped [SPLITS] [THREADS] [--before NAME]
     (--before: the model compared with, quadruped_small_v6 unless named)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.via_rest import REST_DRIVER, rest_body
# beside this script
from release_pairs import append, family_rows, mean, paired, paired_release, paired_tables, setting_rows

SAMPLES, SMPL_SAMPLES = 128, 32
OUT = Path(__file__).with_suffix(".md")
#: the human's best setting (README): mirror-averaged via rest, rigid, driving-corrected
BEST = {"self_correct": True, "via_rest": True, "rigid": True, "drive_correct": True, "mirror": True}
#: the quadruped's best (benchmarks/drive_correct.md): via rest, self-corrected, driving-corrected
QUADRUPED_BEST = {"self_correct": True, "via_rest": True, "drive_correct": True}
REPLACED = "quadruped_small_v6"


def human(out: Path = OUT, command: str = "`python benchmarks/explore_mild.py --human`",
          title: str = "## The human: the shipped lart_small with the best setting", threads: int = 2) -> None:
    """The shipped lart_small and rest driver with the best setting on the release's samples,
    appended to `out` under `title` (rest_driver_mild.py writes its own file with it)."""
    torch.set_num_threads(threads)
    start = time.time()
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)

    def answers(t, wanted):
        return {s: transfer(model, t["driving"], t["target"], rest_driver=driver, target_faces=t["target_faces"],
                            driving_faces=t["driving_faces"], **BEST) for s in wanted}

    lines, families = [], []
    for split, samples, resolution in (("seen", SAMPLES, "small"), ("unseen", SAMPLES, "small"),
                                       ("seen", SMPL_SAMPLES, "smpl")):
        ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=0, target_resolution=resolution))
        rows = setting_rows(ds, answers, ["best"])
        pmds = np.array([r["best"] for r in rows]) * 1e4
        lo, hi = bootstrap_ci(pmds)
        posed, rest = ([r for r in rows if r["at_rest"] == flag] for flag in (False, True))
        label = split + (", 6,890-vertex target" if resolution == "smpl" else "")
        lines.append(f"| {label} | {samples} | {pmds.mean():.2f} [{lo:.2f}, {hi:.2f}] | {mean(posed, 'best') * 1e4:.2f} "
                     f"| {mean(rest, 'best') * 1e4:.2f} | {mean(rows, 'normals best'):.2f} |")
        if resolution == "small":
            families += family_rows(split, rows, ("best",))
        print(lines[-1], flush=True)
    append(out, [title, "",
                 f"{command}; torch {torch.__version__}, {threads} threads, {cpu_model()}, "
                 f"{(time.time() - start) / 60:.1f} min. `--via-rest --rigid --drive-correct --mirror` (rest driver "
                 "answering), the release evaluation's samples (seed 0). PMD x 1e-4 [95% bootstrap interval]; "
                 "face normals in degrees.", "",
                 "| split | samples | PMD | posed | at rest | normals |", "|---|---|---|---|---|---|", *lines, "",
                 "| family | samples | best / no motion |", "|---|---|---|", *families, ""])


def quadruped(splits=("seen", "unseen"), threads: int = 2, before: str = REPLACED) -> None:
    """The quadruped's best setting, `before` (a shipped name) against the shipped quadruped_small, paired."""
    from data_gen.domains import domain as domain_named

    torch.set_num_threads(threads)
    start = time.time()
    models = {"before": load_pretrained(before), "chosen": load_pretrained("quadruped_small")}
    scale, rest = domain_named("quadruped").scale, rest_body("quadruped")

    def answers(t, wanted):
        return {s: transfer(models[s], t["driving"], t["target"], scale=scale, rest=rest, target_faces=t["target_faces"],
                            driving_faces=t["driving_faces"], **QUADRUPED_BEST) for s in wanted}

    def rows_of(split, samples, _resolution):
        ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=0, domain="quadruped"))
        return paired(setting_rows(ds, answers, ["before", "chosen"]), "before", "chosen")

    summary, families, _ = paired_release([(split, SAMPLES, "small") for split in splits], rows_of)
    append(OUT, [f"## The quadruped: {before} against the shipped quadruped_small, both with its best setting", "",
                 f"`python benchmarks/explore_mild.py --quadruped {' '.join(splits)}{'' if before == REPLACED else ' --before ' + before}`; {cpu_model()}, {threads} threads, {(time.time() - start) / 60:.1f} min. "
                 f"Via rest (self-corrected, the answer not refined), driving-corrected; before: {before}, "
                 "choice: the shipped quadruped_small. The release evaluation's samples (seed 0). Gain: before - "
                 "choice, its 95% bootstrap interval, samples better.", "",
                 *paired_tables(summary, families)])


if __name__ == "__main__":
    if sys.argv[1] == "--quadruped" and len(sys.argv) > 2:
        # some splits, threads, another model before: e.g. --quadruped unseen 1 --before quadruped_small_v8
        args = sys.argv[2:]
        before = args[args.index("--before") + 1] if "--before" in args else REPLACED
        args = [a for a in args if a not in ("--before", before)]
        quadruped(tuple(a for a in args if not a.isdigit()) or ("seen", "unseen"),
                  int(next((a for a in args if a.isdigit()), 2)), before)
    else:
        {"--human": human, "--quadruped": quadruped}[sys.argv[1]]()
