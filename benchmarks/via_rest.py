"""How much does transferring through the target at rest buy? Each shipped checkpoint, with and without it.

`via_rest` (`lart_mini.pipeline.via_rest`) first asks the model to bring a posed target to
rest (driven by the domain's template at rest, self-corrected, rigidly refined onto the
target's own patches), transfers onto that as well, and blends the two answers, the one via
rest with a share rising to SHARE as the target is further from rest. This script

1. chooses the share on the human's seen split, on samples that are not the release's
   (seed 1): every answer rigidly refined (the package's best combination before), for the
   plain and the self-corrected answer, the target brought to rest by the plain or the
   self-corrected model, shares 0.5-1.0, at 1,200 (128 samples) and 6,890 (24) target
   vertices; and reports how far from rest the estimates are, relative to each target's size,
   for targets at rest and posed (where the ramp's ends come from);
2. reports the chosen setting on the release evaluation's samples (128 per split, seed 0: the
   plain figures equal the checkpoint's eval.json): plain, via rest, self-corrected then via
   rest, and both then rigidly refined, beside self-corrected then refined (the best before);
   the paired gain with a 95% bootstrap interval; posed targets and targets at rest; each
   family's ratio to no motion; for the human the 6,890-vertex target and the bodies that are
   not the template's own (32 samples each);
3. times it: `transfer` of 30 SMPL-sized driving frames onto a posed target of 6,890 and
   28,000 vertices, plain and via rest, in turns (3 rounds, medians).

Steps 1 and 2 keep the unposing of their time (one round, the unposer self-corrected at alpha
0.4); the bodies go through `evaluate`, the package's setting now. The rounds and the
unposer's alpha were chosen later (benchmarks/via_rest_rounds.py).

The share is chosen on step 1's rows alone; the unseen split, the other domains and the
bodies are reported, never chosen on.

Run: python benchmarks/via_rest.py [checkpoint ...]   (default lart_small, quadruped_small and
hand_small). Writes benchmarks/via_rest.md. `python benchmarks/via_rest.py --cost` times step 3
alone and rewrites only that table of via_rest.md (the rest stays as its full run wrote it).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset, make_triplet
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import domain_of, load_model, shipped
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.rigid import RigidRefiner
from lart_mini.pipeline.self_correct import SelfCorrected
from lart_mini.pipeline.via_rest import RAMP, SHARE, at_rest, distance, rest_body, share, via_rest
from release_pairs import body_pairs, cost_rows, family_rows, mean, target_kind_cells  # benchmarks/release_pairs.py, beside this script

SAMPLES = 128
TOPS = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
CHOICE_SAMPLES = {"small": 128, "smpl": 24}
OUT = Path(__file__).with_suffix(".md")
COST_FRAMES, COST_ROUNDS = 30, 3


@torch.no_grad()
def choice_rows(model, resolution: str, samples: int) -> tuple[list[str], list[str]]:
    """(grid rows, distance rows) on the human's seen split, seed 1, at one target resolution."""
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=samples, seed=1, target_resolution=resolution))
    corrected, rest = SelfCorrected(model), rest_body("human")
    runs = {"plain": model, "self-corrected": corrected}
    got, far = {}, {}
    for i in range(samples):
        trip = ds.triplet(i)
        t = TripletDataset.tensors(trip)
        d, tg, gt = t["driving"][None], t["target"][None], t["ground_truth"]
        refiners = [RigidRefiner(tg[0], t["target_faces"])]
        direct = {a: run(d, tg)[0] for a, run in runs.items()}
        for a, x in direct.items():
            got.setdefault((a, "-", 0.0), []).append(float(pmd(refiners[0](x), gt)))
        for u, unposer in runs.items():
            estimate = at_rest(unposer, tg, refiners, rest, 3, rounds=1)
            dist = distance(estimate, tg)
            far.setdefault((u, trip.info["target_at_rest"]), []).append(float(dist))
            for a, run in runs.items():
                via = run(d, estimate)[0]
                for top in TOPS:
                    x = direct[a] + share(dist, top) * (via - direct[a])
                    got.setdefault((a, u, top), []).append(float(pmd(refiners[0](x), gt)))
    label = f"{ds.triplet(0).target.shape[0]:,}"
    grid = []
    for (a, u, top), values in got.items():
        mark = " (the package's)" if (a, u, top) == ("self-corrected", "self-corrected", SHARE) else ""
        setting = "refined, not via rest" if u == "-" else f"brought to rest {u}, share {top:g}{mark}"
        grid.append(f"| {label} | {a} | {setting} | {np.mean(values) * 1e4:.3f} |")
    dist = [f"| {label} | {u} | {'at rest' if still else 'posed'} | {len(v)} | {min(v):.5f} | {np.median(v):.5f} "
            f"| {max(v):.5f} |" for (u, still), v in sorted(far.items())]
    return grid, dist


@torch.no_grad()
def split_rows(model, split: str, domain: str) -> list[dict]:
    """Per sample: family, target kind, PMD (m^2) of no motion and of each answer, normal errors."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=SAMPLES, seed=0, domain=domain))
    corrected, rest = SelfCorrected(model), rest_body(domain)
    rows = []
    for i in range(SAMPLES):
        trip = ds.triplet(i)
        t = TripletDataset.tensors(trip)
        d, tg, gt, faces = t["driving"][None], t["target"][None], t["ground_truth"], t["target_faces"]
        refiners = [RigidRefiner(tg[0], faces)]
        answers = {"plain": model(d, tg)[0], "corrected": corrected(d, tg)[0],
                   "via": via_rest(model, d, tg, refiners, rest, unpose=corrected, rounds=1)[0],
                   "corrected_via": via_rest(corrected, d, tg, refiners, rest, unpose=corrected, rounds=1)[0]}
        answers["corrected_rigid"] = refiners[0](answers["corrected"])
        answers["all"] = refiners[0](answers["corrected_via"])
        row = {"family": trip.info["family"], "at_rest": trip.info["target_at_rest"],
               "still": float(pmd(tg.expand_as(gt[None])[0], gt))}
        for name, x in answers.items():
            row[name] = float(pmd(x, gt))
            row[f"normals_{name}"] = float(normal_error_deg(x, gt, faces).mean())
        rows.append(row)
    return rows


def gain(rows, before: str, after: str) -> str:
    """`mean [lo, hi], k of n`: the per-sample gain before - after (x 1e-4) and where it is positive."""
    g = (np.array([r[before] for r in rows]) - np.array([r[after] for r in rows])) * 1e4
    lo, hi = bootstrap_ci(g)
    return f"{g.mean():+.2f} [{lo:+.2f}, {hi:+.2f}], {(g > 0).sum()} of {len(g)}"


def tables(name: str, split: str, rows: list[dict]) -> tuple[list[str], list[str]]:
    """(the summary row, the family rows) of one checkpoint and split."""
    summary = [f"| {name} {split} | {mean(rows, 'plain') * 1e4:.2f} | {mean(rows, 'via') * 1e4:.2f} "
               f"| {gain(rows, 'plain', 'via')} "
               + target_kind_cells(rows, "plain", "via") +
               f"| {mean(rows, 'corrected_via') * 1e4:.2f} | {mean(rows, 'corrected_rigid') * 1e4:.2f} "
               f"| {mean(rows, 'all') * 1e4:.2f} | {gain(rows, 'corrected_rigid', 'all')} "
               f"| {mean(rows, 'normals_plain'):.1f} / {mean(rows, 'normals_corrected_rigid'):.1f} "
               f"/ {mean(rows, 'normals_all'):.1f} |"]
    families = family_rows(f"{name} {split}", rows, ("plain", "via", "corrected_rigid", "all"))
    return summary, families


def main(names: list[str]) -> None:
    torch.set_num_threads(2)
    start = time.time()
    grid, dists, summaries, families, bodies, costs, human = [], [], [], [], [], [], None
    for name in names:
        model, payload = load_model(shipped(name))
        domain = domain_of(payload)
        if domain == "human":
            human = name
            for resolution, samples in CHOICE_SAMPLES.items():
                g, d = choice_rows(model, resolution, samples)
                grid, dists = grid + g, dists + d
        for split in ("seen", "unseen"):
            s, f = tables(name, split, split_rows(model, split, domain))
            summaries += s
            families += f
        if domain == "human":
            via = body_pairs(model, name, via_rest=True)
            best = {label: r for label, _, r in body_pairs(model, name, self_correct=True, rigid=True)}
            every = {label: r for label, _, r in body_pairs(model, name, self_correct=True, via_rest=True, rigid=True)}
            bodies = [f"| {label} | {p['pmd'] * 1e4:.2f} | {v['pmd'] * 1e4:.2f} | {best[label]['pmd'] * 1e4:.2f} "
                      f"| {every[label]['pmd'] * 1e4:.2f} "
                      f"| {p['pmd'] / p['no_motion_pmd']:.3f} -> {every[label]['pmd'] / every[label]['no_motion_pmd']:.3f} "
                      f"| {p['normal_error_deg']:.1f} -> {every[label]['normal_error_deg']:.1f} |"
                      for label, p, v in via]
            costs = posed_cost_rows(model)
    text = [
        "# Via rest: each checkpoint's answer blended with its transfer onto the target brought to rest first",
        "",
        f"`python benchmarks/via_rest.py {' '.join(names)}`; torch {torch.__version__}, {torch.get_num_threads()} "
        f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. PMD x 1e-4.",
    ]
    if grid:
        text += [
            "",
            f"The choice, {human} on the seen split's samples of seed 1 (not the release's): "
            f"{CHOICE_SAMPLES['small']} samples at 1,200 target vertices, {CHOICE_SAMPLES['smpl']} at 6,890. "
            "Every answer rigidly refined at the end (`rigid`, the package's setting). The answer: the plain "
            "model's or the self-corrected one; the target brought to rest by the plain or the self-corrected "
            f"model; share: the answer via rest's share for a clearly posed target (ramp {RAMP}).",
            "",
            "| target vertices | answer | setting | PMD |",
            "|---|---|---|---|",
            *grid,
            "",
            "How far the estimate at rest is from the target, relative to its size (`via_rest.distance`: mean "
            "squared distance over mean squared radius), by the model that brought it to rest and the kind of "
            "target:",
            "",
            "| target vertices | brought to rest | target | samples | min | median | max |",
            "|---|---|---|---|---|---|---|",
            *dists,
        ]
    text += [
        "",
        f"The package's setting (share {SHARE:g}, ramp {RAMP}, the target brought to rest self-corrected) on the "
        f"release evaluation's samples ({SAMPLES} per split, seed 0; plain equals eval.json). Gains are per sample, "
        "mean [95% bootstrap interval], samples better; posed targets and targets at rest (PMD); sc: self-corrected "
        "(alpha 0.4); rigid: rigidly refined; normals: mean face-normal error in degrees, plain / sc + rigid / "
        "sc + via rest + rigid.",
        "",
        "| checkpoint, split | plain | via rest | gain | posed targets | targets at rest | sc + via rest "
        "| sc + rigid (best before) | sc + via rest + rigid | gain over sc + rigid | normals |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *summaries,
        "",
        "Each family's PMD over its no-motion PMD: plain, via rest, sc + rigid, sc + via rest + rigid:",
        "",
        "| checkpoint, split: family | samples | plain | via rest | sc + rigid | sc + via rest + rigid |",
        "|---|---|---|---|---|---|",
        *families,
    ]
    if bodies:
        text += ["", f"{human}: target bodies (seen split, 32 samples; plain from eval.json, the same samples):", "",
                 "| target body | plain | via rest | sc + rigid | sc + via rest + rigid | ratio to no motion "
                 "| normals (degrees) |", "|---|---|---|---|---|---|---|", *bodies,
                 "", *cost_table(human, costs)]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


def posed_cost_rows(model) -> list[str]:
    """`cost_rows` of via_rest on the first seen sample whose target is posed (onto one at rest it costs the unposing only)."""
    posed = next(i for i in range(64)
                 if not make_triplet(TripletConfig(split="seen", frames=COST_FRAMES), i).info["target_at_rest"])
    return cost_rows(model, COST_FRAMES, COST_ROUNDS, index=posed, via_rest=True)


def cost_table(name: str, costs: list[str], note: str = "") -> list[str]:
    return [f"{name}: what it costs, `transfer` of {COST_FRAMES} SMPL-sized driving frames "
            f"(N1 = 6,890) onto a posed target, ms per output frame, medians of {COST_ROUNDS} rounds in turns{note}:",
            "", "| N2 | plain | via rest | ratio |", "|---|---|---|---|", *costs]


def cost_only(name: str = "lart_small") -> None:
    """Step 3 alone: rewrite via_rest.md's cost table (from its heading to the end of the file)."""
    torch.set_num_threads(2)
    start = time.time()
    model, _ = load_model(shipped(name))
    costs = posed_cost_rows(model)
    note = (f" (`python benchmarks/via_rest.py --cost`, rerun alone: torch {torch.__version__}, "
            f"{torch.get_num_threads()} threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min)")
    lines = OUT.read_text().splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith(f"{name}: what it costs"))
    OUT.write_text("\n".join(lines[:head] + cost_table(name, costs, note)) + "\n")
    print("\n".join(cost_table(name, costs, note)))


if __name__ == "__main__":
    if sys.argv[1:] == ["--cost"]:
        cost_only()
    else:
        main(sys.argv[1:] or ["lart_small", "quadruped_small", "hand_small"])
