"""How much does the rigid refinement buy? Each shipped checkpoint, plain and refined.

The rigid refinement (`lart_mini.pipeline.rigid`) moves every output frame to the nearest
surface made of the target's own patches, turned (as rigid as possible, with a pull of
WEIGHT towards the model's answer). This script

1. chooses its settings on the human's seen split, on samples that are not the release's
   (seed 1): PMD, face-normal error and edge distortion for a grid of weights, patch counts
   and rounds, at 1,200 and at 6,890 target vertices;
2. reports the chosen settings on the release evaluation's samples (the first 128 of the
   seen and unseen splits, seed 0: the plain figures equal the checkpoint's eval.json):
   plain, refined, self-corrected, both; the paired gain with a 95% bootstrap interval;
   the targets posed and at rest; each family's ratio to no motion; for the human also the
   6,890-vertex target and the bodies that are not the template's own (32 samples each);
3. times it: `transfer` of 30 SMPL-sized driving frames onto 6,890 and 28,000 target
   vertices, plain and refined, in turns (3 rounds, medians).

The settings are chosen on step 1's rows alone; the unseen split, the other domains and the
bodies are reported, never chosen on.

Run: python benchmarks/rigid.py [checkpoint ...]   (default lart_small, quadruped_small and
hand_small). Writes benchmarks/rigid.md.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import edge_distortion, normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import domain_of, load_model, shipped
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.rigid import ANCHORS, ITERATIONS, WEIGHT, RigidRefiner
from lart_mini.pipeline.self_correct import SelfCorrected
from release_pairs import body_pairs, cost_rows, family_rows, mean, target_kind_cells  # benchmarks/release_pairs.py, beside this script

SAMPLES = 128
#: The choice grid, and its samples at 1,200 and 6,890 target vertices (seen split, seed 1).
WEIGHTS, PATCHES, ROUNDS = (37.5, 75.0, 150.0), (128, 256, 512), (10, 20, 40)
CHOICE_SAMPLES = {"small": 64, "smpl": 16}
OUT = Path(__file__).with_suffix(".md")
COST_FRAMES, COST_ROUNDS = 30, 3


def scores(x, gt, faces) -> tuple[float, float, float]:
    """(PMD m^2, face-normal error degrees, edge distortion) of one answer (T, N, 3)."""
    return float(pmd(x, gt)), float(normal_error_deg(x, gt, faces).mean()), float(edge_distortion(x, gt, faces).mean())


@torch.no_grad()
def grid_rows(model, label: str, samples: int, weights, patches, rounds, **config) -> list[str]:
    """Table rows `| label | setting | PMD | normals | edge distortion |`: the plain answer and
    every (weight, patches, rounds) of the grid, means over the seen split's first `samples`
    of seed 1 (`config`: more TripletConfig fields, e.g. domain or target_resolution)."""
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=samples, seed=1, **config))
    got = {}
    for i in range(samples):
        t = TripletDataset.tensors(ds.triplet(i))
        tg, gt, faces = t["target"], t["ground_truth"], t["target_faces"]
        plain = model(t["driving"][None], tg[None])[0]
        got.setdefault("plain", []).append(scores(plain, gt, faces))
        for w in weights:
            for m in patches:
                refiner = RigidRefiner(tg, faces, w, 0, m)  # the target's work once for every number of rounds
                for k in rounds:
                    refiner.iterations = k
                    got.setdefault((w, m, k), []).append(scores(refiner(plain), gt, faces))
    lines = []
    for key, rows in got.items():
        p, normals, edges = np.mean(rows, axis=0)
        setting = "plain" if key == "plain" else f"weight {key[0]:g}, {key[1]} patches, {key[2]} rounds"
        mark = " (the package's)" if key == (WEIGHT, ANCHORS, ITERATIONS) else ""
        lines.append(f"| {label} | {setting}{mark} | {p * 1e4:.3f} | {normals:.2f} | {edges:.3f} |")
    return lines


def choice(model) -> list[str]:
    """Table rows of the grid on the human's seen split (seed 1), at 1,200 and 6,890 target vertices."""
    return [row for resolution, samples in CHOICE_SAMPLES.items()
            for row in grid_rows(model, "1,200" if resolution == "small" else "6,890", samples,
                                 WEIGHTS, PATCHES, ROUNDS, target_resolution=resolution)]


@torch.no_grad()
def split_rows(model, split: str, domain: str) -> list[dict]:
    """Per sample: family, target kind, PMD (m^2) of no motion / plain / refined / self-corrected / both, surface measures."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=SAMPLES, seed=0, domain=domain))
    corrected = SelfCorrected(model)
    rows = []
    for i in range(SAMPLES):
        trip = ds.triplet(i)
        t = TripletDataset.tensors(trip)
        d, tg, gt, faces = t["driving"][None], t["target"][None], t["ground_truth"], t["target_faces"]
        refiner = RigidRefiner(tg[0], faces)
        answers = {"plain": model(d, tg)[0], "corrected": corrected(d, tg)[0]}
        answers["rigid"], answers["both"] = refiner(answers["plain"]), refiner(answers["corrected"])
        row = {"family": trip.info["family"], "at_rest": trip.info["target_at_rest"],
               "still": float(pmd(tg.expand_as(gt[None])[0], gt))}
        for name, x in answers.items():
            row[name], row[f"normals_{name}"], row[f"edges_{name}"] = scores(x, gt, faces)
        rows.append(row)
    return rows


def tables(name: str, split: str, rows: list[dict]) -> tuple[list[str], list[str]]:
    """(the summary row, the family rows) of one checkpoint and split."""
    plain, rigid = np.array([r["plain"] for r in rows]), np.array([r["rigid"] for r in rows])
    gain = (plain - rigid) * 1e4
    lo, hi = bootstrap_ci(gain)
    summary = [f"| {name} {split} | {plain.mean() * 1e4:.2f} | {rigid.mean() * 1e4:.2f} "
               f"| {gain.mean():+.2f} [{lo:+.2f}, {hi:+.2f}] | {(gain > 0).sum()} of {len(gain)} "
               + target_kind_cells(rows, "plain", "rigid") +
               f"| {mean(rows, 'normals_plain'):.1f} -> {mean(rows, 'normals_rigid'):.1f} "
               f"| {mean(rows, 'edges_plain'):.3f} -> {mean(rows, 'edges_rigid'):.3f} "
               f"| {mean(rows, 'corrected') * 1e4:.2f} | {mean(rows, 'both') * 1e4:.2f} "
               f"({mean(rows, 'normals_both'):.1f} deg) |"]
    families = family_rows(f"{name} {split}", rows, ("plain", "rigid", "both"))
    return summary, families


def main(names: list[str]) -> None:
    torch.set_num_threads(2)
    start = time.time()
    grid, summaries, families, bodies, costs, human = [], [], [], [], [], None
    for name in names:
        model, payload = load_model(shipped(name))
        domain = domain_of(payload)
        if domain == "human":
            human = name
            grid = choice(model)
        for split in ("seen", "unseen"):
            s, f = tables(name, split, split_rows(model, split, domain))
            summaries += s
            families += f
        if domain == "human":
            plain_bodies = body_pairs(model, name, rigid=True)
            both_bodies = {label: r for label, _, r in body_pairs(model, name, rigid=True, self_correct=True)}
            bodies += [f"| {label} | {p['pmd'] * 1e4:.2f} | {r['pmd'] * 1e4:.2f} | {both_bodies[label]['pmd'] * 1e4:.2f} "
                       f"| {p['pmd'] / p['no_motion_pmd']:.3f} -> {r['pmd'] / r['no_motion_pmd']:.3f} "
                       f"| {p['normal_error_deg']:.1f} -> {r['normal_error_deg']:.1f} "
                       f"| {p['edge_distortion']:.3f} -> {r['edge_distortion']:.3f} |"
                       for label, p, r in plain_bodies]
            costs = cost_rows(model, COST_FRAMES, COST_ROUNDS, rigid=True)
    setting = f"weight {WEIGHT:g}, {ANCHORS} patches, {ITERATIONS} rounds"
    text = [
        "# Rigid refinement: each checkpoint plain and with its answer made of the target's own patches, turned",
        "",
        f"`python benchmarks/rigid.py {' '.join(names)}`; torch {torch.__version__}, {torch.get_num_threads()} "
        f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. PMD x 1e-4.",
    ]
    if grid:
        text += [
            "",
            f"The choice, {human} on the seen split's samples of seed 1 (not the release's): "
            f"{CHOICE_SAMPLES['small']} samples at 1,200 target vertices, {CHOICE_SAMPLES['smpl']} at 6,890. "
            "Weight: the pull towards the model's answer, times the target's area; patches: how many pieces "
            "of the target turn as one; rounds: rotation / position alternations. Mean face-normal error in "
            "degrees, edge distortion |length / true length - 1|.",
            "",
            "| target vertices | setting | PMD | normals | edge distortion |",
            "|---|---|---|---|---|",
            *grid,
        ]
    text += [
        "",
        f"The package's setting ({setting}) on the release evaluation's samples ({SAMPLES} per split, seed 0; "
        "plain equals eval.json). Gain is plain minus refined per sample, mean [95% bootstrap interval]; "
        "targets posed and at rest (PMD); face-normal error (degrees) and edge distortion; self-corrected "
        "(`self_correct`, alpha 0.4) and self-corrected then refined.",
        "",
        "| checkpoint, split | plain | refined | gain | samples better | posed targets | targets at rest "
        "| normals | edge distortion | self-corrected | both |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *summaries,
        "",
        "Each family's PMD over its no-motion PMD: plain, refined, self-corrected then refined:",
        "",
        "| checkpoint, split: family | samples | plain | refined | both |",
        "|---|---|---|---|---|",
        *families,
    ]
    if bodies:
        text += ["", f"{human}: target bodies (seen split, 32 samples; plain from eval.json, the same samples):", "",
                 "| target body | plain | refined | both | ratio to no motion | normals (degrees) | edge distortion |",
                 "|---|---|---|---|---|---|---|", *bodies,
                 "", f"{human}: what it costs, `transfer` of {COST_FRAMES} SMPL-sized driving frames "
                 f"(N1 = 6,890), ms per output frame, medians of {COST_ROUNDS} rounds in turns:", "",
                 "| N2 | plain | refined | ratio |", "|---|---|---|---|", *costs]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    main(sys.argv[1:] or ["lart_small", "quadruped_small", "hand_small"])
