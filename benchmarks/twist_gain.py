"""A study: the best setting under-twists the limbs; turning each limb patch further about its own axis.

benchmarks/where_errors.md found the human's face-normal error in its arms, each arm segment
turned 17-21 degrees from the truth, most of it a twist about the bone. This asks first how
that twist error relates to the twist the segment had to make (target as given -> truth; a
vertex's segment is its strongest joint, data_gen's skinning weights): if the answer's twist
falls short by a steady share of the needed one, the error twist regresses on the needed twist
with a negative slope (-1: no twist made at all).

It then tries the correction that finding suggests, needing no skeleton (`lart_mini.pipeline.twist`,
whose docstring states it): each piece of the target's surface around a rigid-refinement
patch is turned on about its own long axis by a gain x its elongation x the twist the answer
made there; gain 0 is the answer as it was. (Refining the turned answer again onto the
target's patches was tried on 3 samples first: refining twice alone made the best setting's
answer worse, PMD 1.61 -> 1.89, so the pieces' turns are blended smoothly instead.)

A first look on 3 of the choice samples below (with the elongation itself as each piece's
share, and each piece centred on its patch's vertex nearest the patch's mean, since replaced
by the patch's anchor: that tied in two-vertex patches) bettered the normals (7.67 -> 7.36
degrees at 1,200 vertices, 11.24 -> 9.71 at 6,890, gain 0.5 to 0.75) but cost PMD at 1,200 on
all three; the torso's pieces (elongation 0.2-0.35) have no bone to twist about, so a second
share, limbs only (`LIMBS`: a ramp of the elongation from 0.5 to 0.8), was added before the
run below.

The rule, fixed before that run: on the human's seen split, samples of seed 1 (not the release
evaluation's), 64 at 1,200 target vertices and 16 at 6,890, with the best setting
(`--via-rest --rigid --drive-correct --mirror`), gains 0.25, 0.5, 0.75, 1 and 1.5 with either share
(`VARIANTS`) and gain 0: the chosen one has the lowest face-normal error (mean over the two
resolutions' means) among those whose PMD at 1,200 vertices is not worse than gain 0's (the
paired 95% interval of the gain over gain 0 holds 0 or lies above it). A chosen gain above 0 is
worth a transfer option and a release evaluation; nothing ships from this file alone.

Run: python benchmarks/twist_gain.py [THREADS]   (about 9 min at 1 thread on a 2-core EPYC),
writing twist_gain.md and twist_gain.json beside it; then python benchmarks/twist_gain.py
--release [THREADS] (the chosen variant against the best setting on the release evaluation's
samples, paired; appended to twist_gain.md).
"""
from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.twist import TwistGain, twist_angles
from lart_mini.pipeline.via_rest import REST_DRIVER
# beside this script
from explore_mild import BEST, SAMPLES, SMPL_SAMPLES
from mirror_best import vertices
from release_pairs import (append, chosen_in, paired, paired_release, paired_tables, setting_rows,
                           write_choice)
from where_errors import segment_rotation, turn_and_twist

OUT = Path(__file__).with_suffix(".md")
GAINS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5)
#: The limbs-only share: 0 below the first elongation, 1 above the second (a 1,200-vertex body's
#: torso pieces are 0.2-0.35, its hips' 0.5, its arms' and knees' 0.6-0.85).
LIMBS = (0.5, 0.8)
#: (gain, limbs-only) pairs tried; gain 0 is the same answer either way.
VARIANTS = [(0.0, False)] + [(g, limbs) for limbs in (False, True) for g in GAINS[1:]]
CHOICE_SAMPLES = {"small": 64, "smpl": 16}
ARMS = ("left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist")


def variant(fix: TwistGain, gain: float, limbs: bool) -> TwistGain:
    """`fix` with another gain, and with `limbs` each piece's share the `LIMBS` ramp of its elongation."""
    out = copy.copy(fix)
    out.gain = gain
    if limbs:
        out.elongation = np.clip((fix.elongation - LIMBS[0]) / (LIMBS[1] - LIMBS[0]), 0, 1)
    return out


def choose(threads: int) -> None:
    torch.set_num_threads(threads)
    start = time.time()
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    tmpl = {res: domain("human").template(res) for res in CHOICE_SAMPLES}
    got, need_err = {}, []
    for res, count in CHOICE_SAMPLES.items():
        ds = TripletDataset(TripletConfig(split="seen", target_resolution=res, length=count, seed=1))
        rows = []
        for k in range(count):
            t = ds.triplet(k)
            it = TripletDataset.tensors(t)
            best = transfer(model, it["driving"], it["target"], rest_driver=driver, target_faces=it["target_faces"],
                            driving_faces=it["driving_faces"], **BEST)
            gt, f = it["ground_truth"], it["target_faces"]
            fix = TwistGain(it["target"], f)
            joint = tmpl[res].weights[t.target_perm].argmax(1)
            row = {}
            segments = [joint == tmpl[res].skeleton.names.index(s) for s in ARMS]  # (N,) masks
            truth = gt.double().numpy()  # (T, N, 3)
            for gain, limbs in VARIANTS:
                out = variant(fix, gain, limbs)(best)
                arms = [turn_and_twist(o[m], g[m]) for m in segments
                        for o, g in zip(out.double().numpy(), truth)] if res == "small" else None
                row[label(gain, limbs)] = (pmd(out, gt).item(), normal_error_deg(out, gt, f).mean().item(),
                                           None if arms is None else np.mean(arms, axis=0).tolist())
            if res == "small":  # the error's twist against the needed one, signed, per arm segment and frame
                for m in segments:
                    for o, g in zip(best.double().numpy(), truth):
                        axis = np.linalg.svd(g[m] - g[m].mean(0), full_matrices=False)[2][0]  # the truth's
                        need_err.append((signed_twist(it["target"].double().numpy()[m], g[m], axis),
                                         signed_twist(g[m], o[m], axis), bool(t.info["target_at_rest"])))
            rows.append(row)
            print(res, k, f"{time.time() - start:.0f}s", flush=True)
        got[res] = rows
    write(got, need_err, threads, time.time() - start)


def signed_twist(src: np.ndarray, dst: np.ndarray, axis: np.ndarray) -> float:
    """Degrees, signed: the twist part about unit `axis` of the rotation turning src (n, 3) onto dst
    (`segment_rotation`). One axis for the twists to be compared: an eigenvector's sign is arbitrary."""
    return float(np.degrees(twist_angles(segment_rotation(src, dst), axis)))


def label(gain: float, limbs: bool) -> str:
    return "gain 0 (the best setting as it is)" if gain == 0 else f"gain {gain}{', limbs only' if limbs else ''}"


def write(got: dict, need_err: list, threads: int, seconds: float) -> None:
    keys = [label(*v) for v in VARIANTS]
    means = {res: {k: np.mean([r[k][:2] for r in rows], axis=0).tolist() for k in keys} for res, rows in got.items()}
    control = np.array([r[keys[0]][0] for r in got["small"]])
    passing, table = [], []
    for k in keys:
        diff = (control - np.array([r[k][0] for r in got["small"]])) * 1e4  # > 0: better than gain 0
        lo, hi = bootstrap_ci(diff)
        normals = float(np.mean([means[res][k][1] for res in means]))
        if hi >= 0:
            passing.append((normals, k))
        arms = np.mean([r[k][2] for r in got["small"]], axis=0)
        table.append((k, diff.mean(), lo, hi, int((diff > 0).sum()), normals, arms))
    chosen = min(passing)[1]
    a = np.array(need_err, dtype=float)
    fits = []
    for name, m in (("all", np.ones(len(a), bool)), ("targets at rest", a[:, 2] == 1), ("posed targets", a[:, 2] == 0)):
        slope = np.polyfit(a[m, 0], a[m, 1], 1)[0]
        fits.append(f"| {name} | {m.sum()} | {np.abs(a[m, 0]).mean():.1f} | {np.abs(a[m, 1]).mean():.1f} | "
                    f"{np.corrcoef(a[m, 0], a[m, 1])[0, 1]:.2f} | {slope:.2f} |")
    lines = [f"| {k} | "
             + " | ".join(f"{means[res][k][0] * 1e4:.3f} | {means[res][k][1]:.2f}" for res in means) + " | "
             + next(f"{d:+.3f} [{lo:+.3f}, {hi:+.3f}] | {better} of {len(control)} | {nm:.2f} | "
                    f"{arm[0]:.1f} | {arm[1]:.1f}"
                    for g, d, lo, hi, better, nm, arm in table if g == k)
             + (" (chosen)" if k == chosen else "") + " |" for k in keys]
    text = ["# A study: the limbs' missing twist, and turning limb patches further about their axes", "",
            "`benchmarks/twist_gain.py` (its docstring states the correction and the rule, fixed before the run). "
            f"`python benchmarks/twist_gain.py {threads}`; torch {torch.__version__}, "
            f"{threads} thread{'s' if threads != 1 else ''}, {cpu_model()}, "
            f"{seconds / 60:.1f} min. The human's seen split, samples of seed 1 (not the release's), the shipped "
            "lart_small and rest driver with the best setting (`--via-rest --rigid --drive-correct --mirror`). "
            "PMD x 1e-4.", "",
            "## The twist the answer misses", "",
            f"Each arm segment (shoulder, elbow, wrist; {len(a)} segment-frames of the "
            f"{len(got['small'])} samples at 1,200 vertices): the twist it had to make (the target as given -> the "
            "truth) and the error's twist (the truth -> the answer), signed, degrees, about the segment's own long "
            "axis in the truth; the error's slope on the needed twist (-1: none of the twist made, 0: no "
            "relation).", "",
            "| segments | segment-frames | needed twist, mean abs | error twist, mean abs | correlation | slope |",
            "|---|---|---|---|---|---|", *fits, "",
            "## The correction's gains", "",
            "PMD and face normals (degrees) at each resolution; at 1,200 vertices the paired gain in PMD over gain 0 "
            "(> 0 better) with its 95% bootstrap interval, the normals' mean over the resolutions (the rule's score) "
            "and the arm segments' turn from the truth and its twist (degrees, mean over segments and frames).", "",
            "| answer | " + " | ".join(f"PMD at {vertices(res)} | normals at {vertices(res)}" for res in means)
            + " | PMD gain over gain 0 | samples better | normals, mean | arm turn | of it twist |",
            "|---" * (2 * len(means) + 6) + "|", *lines, "",
            f"Chosen by the rule: {chosen}.", ""]
    write_choice(OUT, text, chosen, means)


def release(threads: int) -> None:
    """The chosen gain against the best setting on the release evaluation's samples, paired, appended to OUT."""
    torch.set_num_threads(threads)
    start = time.time()
    chosen = chosen_in(OUT)
    gain, limbs = next(v for v in VARIANTS if label(*v) == chosen)
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)

    def answers(t, wanted):
        best = transfer(model, t["driving"], t["target"], rest_driver=driver, target_faces=t["target_faces"],
                        driving_faces=t["driving_faces"], **BEST)
        return {"before": best, "chosen": variant(TwistGain(t["target"], t["target_faces"]), gain, limbs)(best)}

    def rows_of(split, samples, resolution):
        ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=0, target_resolution=resolution))
        return paired(setting_rows(ds, answers, ["before", "chosen"]), "before", "chosen")

    summary, families, got = paired_release((("seen", SAMPLES, "small"), ("unseen", SAMPLES, "small"),
                                             ("seen", SMPL_SAMPLES, "smpl")), rows_of)
    normals = [f"- {name}: {np.mean([r['normals_before'] for r in rows]):.2f} -> "
               f"{np.mean([r['normals_chosen'] for r in rows]):.2f} degrees" for name, rows in got.items()]
    text = [f"## Release: the best setting, then with {chosen}", "",
            f"`python benchmarks/twist_gain.py --release {threads}`; torch {torch.__version__}, "
            f"{threads} thread{'s' if threads != 1 else ''}, "
            f"{cpu_model()}, {(time.time() - start) / 60:.1f} min. The release evaluation's samples (seed 0), "
            "`--via-rest --rigid --drive-correct --mirror` before, the same answers turned after; PMD x 1e-4, paired "
            "gain before - after with its 95% bootstrap interval and the samples it is better on.", "",
            *paired_tables(summary, families), "Face normals to two decimals:", "", *normals]
    append(OUT, text)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--release"]:
        release(int(sys.argv[2]) if len(sys.argv) > 2 else 2)
    else:
        choose(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
