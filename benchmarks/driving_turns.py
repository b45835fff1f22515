"""A study, then a choice: the answer re-made of the target's patches turned as the driving body's (`driving_rest=`).

`lart_mini.pipeline.driving_turns` (its docstring says what it does): given the driving body's
rest mesh, each piece of the target at rest takes the turn of its counterpart on the driving
body (from rest to the frame), and every frame is the as-rigid-as-possible surface of those
turned patches pulled towards the pipeline's answer. A target at rest is its own rest; a posed
one is `via_rest`'s estimate, and takes a share of the way from the answer's own turns to the
driving body's.

`python benchmarks/driving_turns.py [THREADS]` (the choice) and `--release [THREADS]`.

The rule, fixed before the run: on the human's seen split, samples of seed 1 (not the release
evaluation's), 64 at 1,200 target vertices and 16 at 6,890, the shipped lart_small and rest
driver with the best setting (`--via-rest --rigid --drive-correct --mirror`) and the driving
body's rest mesh from data_gen (`data_gen.dataset.driving_rest`): of the posed targets' shares
0, 0.5 and 1 (targets at rest take the driving body's turns whole), the one with the lowest
face-normal error (the mean over the two resolutions of its mean over the samples relative to
the best setting's) among those whose mean PMD is not above the best setting's at either
resolution; if none is, the option is not recommended. Reported beside it, not chosen on: the
driving body's rest estimated by the model instead (its first frame brought to rest as
`via_rest` brings a target, the estimate the driving correction makes), share 1.

`--release`: the chosen share (`driving_turns.POSED_SHARE`) against the best setting on the
release evaluation's samples (seed 0; 128 seen and 128 unseen at 1,200 target vertices, 32 seen
at 6,890), paired: the same answers before and after. `--quadruped` and `--hand`: the same on
the first 64 samples a split of theirs, the quadruped with its best setting, the hand via rest.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

import lart_mini.pipeline.inference as inference
import lart_mini.pipeline.via_rest as via_rest_module
from data_gen.dataset import TripletConfig, TripletDataset, driving_rest
from data_gen.domains import domain
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import normal_error_deg
from lart_mini.network.losses import centre, pmd
from lart_mini.pipeline.driving_turns import POSED_SHARE, DrivingTurns
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.via_rest import RAMP, REST_DRIVER, distance, rest_body

from explore_mild import BEST, QUADRUPED_BEST, SAMPLES, SMPL_SAMPLES
from mirror_best import vertices
from release_pairs import (append, chosen_in, paired, paired_release, paired_tables, setting_rows,
                           write_choice)

OUT = Path(__file__).with_suffix(".md")
CHOICE_SAMPLES = {"small": 64, "smpl": 16}
SHARES = (0.0, 0.5, 1.0)
BEFORE = "the best setting"
ESTIMATED = "driving rest estimated by the model, share 1"


def label(share: float) -> str:
    return f"driving turns, posed share {share:g}"


class Captured:
    """Runs `transfer(..., driving_rest=...)` and keeps what `inference.remade` was given and gave,
    and what `via_rest.at_rest` gave (the driving body's estimate at rest comes first)."""

    def __init__(self):
        self.calls, self.rests = [], []
        self._remade, self._at_rest = inference.remade, via_rest_module.at_rest

        def remade(*args):
            out = self._remade(*args)
            self.calls.append((args, out))
            return out

        def at_rest(*args, **kwargs):
            out = self._at_rest(*args, **kwargs)
            self.rests.append(out)
            return out

        inference.remade, via_rest_module.at_rest = remade, at_rest

    def run(self, model, driver, t, driving_rest, how=None, **extra):
        """`transfer` with `how` (default the human's best, `driver` answering) and `driving_rest`:
        (remade's arguments, its answer, transfer's answer)."""
        self.calls.clear(), self.rests.clear()
        out = transfer(model, t["driving"], t["target"], rest_driver=driver, target_faces=t["target_faces"],
                       driving_faces=t["driving_faces"], driving_rest=driving_rest, **(BEST if how is None else how),
                       **extra)
        (args, made), = self.calls
        return args, made, out


def choose(threads: int) -> None:
    torch.set_num_threads(threads)
    start = time.time()
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    cap = Captured()
    keys = [BEFORE] + [label(s) for s in SHARES] + [ESTIMATED]
    got = {}
    for res, count in CHOICE_SAMPLES.items():
        config = TripletConfig(split="seen", target_resolution=res, length=count, seed=1)
        ds = TripletDataset(config)
        rows = []
        for k in range(count):
            trip = ds.triplet(k)
            t = TripletDataset.tensors(trip)
            (answer, driving, target, d_rest, faces, kept, index, _), made, out = cap.run(
                model, driver, t, torch.from_numpy(driving_rest(config, trip)).float())
            posed = bool(kept["distance"][index] > RAMP[0])
            own = kept["estimate"][index] if posed else target
            answers = {BEFORE: answer}
            for s in SHARES:
                answers[label(s)] = DrivingTurns(own, faces, d_rest, share=s if posed else 1.0)(answer, driving)
            first = cap.rests[0][0]  # the driving body's first frame brought to rest (the driving correction's)
            moved = distance(first[None], centre(driving[:1]))[0] > RAMP[0]
            answers[ESTIMATED] = DrivingTurns(own, faces, first if moved else centre(driving[:1])[0])(answer, driving)
            gt = t["ground_truth"]
            rows.append({key: (pmd(a, gt).item(), normal_error_deg(a, gt, t["target_faces"]).mean().item())
                         for key, a in answers.items()} | {"at_rest": not posed})
            if k == 0:  # the package's path gives what is measured here
                shipped = label(POSED_SHARE)
                assert torch.allclose(out, answers[shipped] if posed else answers[label(1.0)], atol=1e-6)
            print(res, k, f"{time.time() - start:.0f}s", {key: round(v[1], 2) for key, v in rows[-1].items()
                                                          if key != "at_rest"}, flush=True)
        got[res] = rows
    write(got, keys, threads, time.time() - start)


def write(got: dict, keys: list[str], threads: int, seconds: float) -> None:
    means = {res: {k: np.mean([r[k] for r in rows], axis=0).tolist() for k in keys} for res, rows in got.items()}
    scores, lines = {}, []
    for k in keys:
        normals = float(np.mean([means[res][k][1] / means[res][BEFORE][1] for res in means]))
        worse = any(means[res][k][0] > means[res][BEFORE][0] for res in means)
        if k.startswith("driving turns") and not worse:
            scores[k] = normals
        cells = []
        for res, rows in got.items():
            diff = np.array([r[BEFORE][0] - r[k][0] for r in rows]) * 1e4  # > 0: better than the best setting
            lo, hi = bootstrap_ci(diff)
            cells.append(f"{means[res][k][0] * 1e4:.3f} | {diff.mean():+.3f} [{lo:+.3f}, {hi:+.3f}], "
                         f"{(diff > 0).sum()} of {len(rows)} | {means[res][k][1]:.2f}")
        lines.append((k, f"| {k} | " + " | ".join(cells) + f" | {normals:.3f} |"))
    chosen = min(scores, key=scores.get) if scores else None
    table = [line[:-2] + (" (chosen) |" if k == chosen else " |") for k, line in lines]
    kinds = []
    for res, rows in got.items():
        for name, sel in (("posed", [r for r in rows if not r["at_rest"]]), ("at rest", [r for r in rows if r["at_rest"]])):
            if not sel:
                continue
            kinds.append(f"| {vertices(res)} | {name} | {len(sel)} | " + " | ".join(
                f"{np.mean([r[k][0] for r in sel]) * 1e4:.2f} / {np.mean([r[k][1] for r in sel]):.1f}" for k in keys) + " |")
    text = ["# A study: the target's patches turned as the driving body's", "",
            "`benchmarks/driving_turns.py` (its docstring states the option and the rule, fixed before the run). "
            f"`python benchmarks/driving_turns.py {threads}`; torch {torch.__version__}, "
            f"{threads} thread{'s' if threads != 1 else ''}, {cpu_model()}, {seconds / 60:.1f} min. The human's seen "
            "split, samples of seed 1 (not the release's), the shipped lart_small and rest driver with the best setting "
            "(`--via-rest --rigid --drive-correct --mirror`), the driving body's rest mesh from data_gen. PMD x 1e-4.",
            "",
            "PMD, its paired gain over the best setting (> 0 better) with the 95% bootstrap interval and the samples "
            "it is better on, and face normals (degrees) at each resolution; last, the rule's score (normals relative "
            "to the best setting's, the mean over the resolutions).", "",
            "| answer | " + " | ".join(f"PMD at {vertices(r)} | gain | normals" for r in got) + " | normals / best |",
            "|---" * (3 * len(got) + 2) + "|", *table, "",
            "By target kind (PMD / normals):", "",
            "| target vertices | targets | samples | " + " | ".join(keys) + " |", "|---" * (len(keys) + 3) + "|",
            *kinds, "",
            f"Chosen by the rule: {chosen or 'none (the option is not recommended)'}.", ""]
    write_choice(OUT, text, chosen, means)


def release(threads: int) -> None:
    """The chosen share against the best setting on the release evaluation's samples, paired, appended to OUT."""
    torch.set_num_threads(threads)
    start = time.time()
    chosen = chosen_in(OUT)
    if chosen != label(POSED_SHARE):
        raise SystemExit(f"driving_turns.POSED_SHARE is {POSED_SHARE}, the choice {chosen}: set it first")
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    cap = Captured()

    def rows_of(split, samples, resolution):
        config = TripletConfig(split=split, frames=3, length=samples, seed=0, target_resolution=resolution)

        def answers(t, wanted):
            (answer, *_), _, out = cap.run(model, driver, t, torch.from_numpy(driving_rest(config, t["triplet"])).float())
            return {BEFORE: answer, "chosen": out}
        return paired(setting_rows(TripletDataset(config), answers, [BEFORE, "chosen"]), BEFORE, "chosen")

    summary, families, got = paired_release((("seen", SAMPLES, "small"), ("unseen", SAMPLES, "small"),
                                             ("seen", SMPL_SAMPLES, "smpl")), rows_of)
    normals = [f"- {name}: {np.mean([r['normals_before'] for r in rows]):.2f} -> "
               f"{np.mean([r['normals_chosen'] for r in rows]):.2f} degrees" for name, rows in got.items()]
    text = [f"## Release: the best setting, then with {chosen}", "",
            f"`python benchmarks/driving_turns.py --release {threads}`; torch {torch.__version__}, "
            f"{threads} thread{'s' if threads != 1 else ''}, "
            f"{cpu_model()}, {(time.time() - start) / 60:.1f} min. The release evaluation's samples (seed 0), "
            "`--via-rest --rigid --drive-correct --mirror` before, the same answers re-made with the driving body's "
            "rest mesh (data_gen's) after; PMD x 1e-4, paired gain before - after with its 95% bootstrap interval and "
            "the samples it is better on.", "",
            *paired_tables(summary, families), "Face normals to two decimals:", "", *normals]
    append(OUT, text)


def other(name: str, threads: int, samples: int = 64) -> None:
    """The quadruped (its best, `--via-rest --drive-correct`, self-corrected) and the hand (via rest;
    it has no best setting) before and after the driving body's turns, paired, appended to OUT."""
    torch.set_num_threads(threads)
    start = time.time()
    model = load_pretrained(f"{name}_small")
    how = QUADRUPED_BEST if name == "quadruped" else {"via_rest": True}
    extra = {"scale": domain(name).scale, "rest": rest_body(name)}
    cap = Captured()

    def rows_of(split, count, resolution):
        config = TripletConfig(split=split, frames=3, length=count, seed=0, domain=name)

        def answers(t, wanted):
            (answer, *_), _, out = cap.run(model, None, t, torch.from_numpy(driving_rest(config, t["triplet"])).float(),
                                           how, **extra)
            return {BEFORE: answer, "chosen": out}
        return paired(setting_rows(TripletDataset(config), answers, [BEFORE, "chosen"]), BEFORE, "chosen")

    summary, families, got = paired_release((("seen", samples, "small"), ("unseen", samples, "small")), rows_of)
    normals = [f"- {split}: {np.mean([r['normals_before'] for r in rows]):.2f} -> "
               f"{np.mean([r['normals_chosen'] for r in rows]):.2f} degrees" for split, rows in got.items()]
    setting = "`--via-rest --drive-correct`, self-corrected (its best)" if name == "quadruped" else "`--via-rest`"
    text = [f"## The {name}: {setting}, then with the driving body's turns", "",
            f"`python benchmarks/driving_turns.py --{name} {threads}`; torch {torch.__version__}, "
            f"{threads} thread{'s' if threads != 1 else ''}, {cpu_model()}, {(time.time() - start) / 60:.1f} min. "
            f"`{name}_small`, the release evaluation's first {samples} samples a split (seed 0), {setting} before, the "
            "same answers re-made with the driving body's rest mesh (data_gen's) after, at the human's posed share; "
            "reported, nothing chosen on it. PMD x 1e-4, paired gain before - after with its 95% bootstrap interval "
            "and the samples it is better on.", "",
            *paired_tables(summary, families), "Face normals to two decimals:", "", *normals]
    append(OUT, text)


if __name__ == "__main__":
    if sys.argv[1] in ("--quadruped", "--hand"):
        other(sys.argv[1][2:], int(sys.argv[2]) if len(sys.argv) > 2 else 2)
    elif sys.argv[1:2] == ["--release"]:
        release(int(sys.argv[2]) if len(sys.argv) > 2 else 2)
    else:
        choose(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
