"""How much does self-correction buy? Each shipped checkpoint, plain and self-corrected.

Self-correction (`lart_mini.pipeline.self_correct`) transfers the target onto itself and
takes a share alpha of that answer's error off every output frame, each vertex's error
turned by its neighbourhood's rotation. For each checkpoint, on the release evaluation's
samples (the first 128 of the seen and unseen splits, seed 0: the plain figures equal the
checkpoint's eval.json), it reports PMD plain and corrected at several alphas (one
self-transfer serves them all: the correction is linear in alpha), the paired gain per
sample at the shipped alpha with a 95% bootstrap interval, how many samples improve, the
correction without the rotations, the face-normal error and edge distortion, and each
family's ratio to no motion. For the human also the combination with mirror averaging,
the 6,890-vertex target and the bodies that are not the template's own (32 samples each),
and what it costs: `transfer` of 30 SMPL-sized driving frames onto 6,890 and 28,000 target
vertices, plain and self-corrected, timed in turns (3 rounds, medians).

Alpha is chosen on the human's seen split; the unseen split, the other domains and the
bodies are reported, never chosen on.

Run: python benchmarks/self_correct.py [checkpoint ...]   (default lart_small,
quadruped_small and hand_small; about 13 minutes on 2 cores). Writes benchmarks/self_correct.md.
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
from lart_mini.pipeline.mirror import MirrorAveraged
from lart_mini.pipeline.self_correct import ALPHA, AnchorFrames, self_correct, self_error
from release_pairs import body_pairs, cost_rows, family_rows, mean, target_kind_cells  # benchmarks/release_pairs.py, beside this script

SAMPLES = 128
ALPHAS = (0.25, 0.4, 0.5, 0.6, 0.75, 1.0)
OUT = Path(__file__).with_suffix(".md")
COST_FRAMES, COST_ROUNDS = 30, 3


@torch.no_grad()
def split_rows(model, split: str, domain: str, with_mirror: bool) -> list[dict]:
    """Per sample: family, target kind, PMD (m^2) plain / per alpha / unturned / still, surface measures."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=SAMPLES, seed=0, domain=domain))
    rows = []
    for i in range(SAMPLES):
        trip = ds.triplet(i)
        t = TripletDataset.tensors(trip)
        d, tg, gt, faces = t["driving"][None], t["target"][None], t["ground_truth"], t["target_faces"]
        plain = model(d, tg)  # (1, T, N2, 3)
        e = self_error(model, tg, d.shape[1])  # (1, N2, 3)
        turned = AnchorFrames(tg).rotate(plain, e)  # (1, T, N2, 3)
        chosen = (plain - ALPHA * turned)[0]
        row = {"family": trip.info["family"], "at_rest": trip.info["target_at_rest"],
               "plain": float(pmd(plain[0], gt)), "still": float(pmd(tg.expand_as(gt[None])[0], gt)),
               **{a: float(pmd((plain - a * turned)[0], gt)) for a in ALPHAS},
               "unturned": float(pmd((plain - ALPHA * e[:, None])[0], gt)),
               "normals_plain": float(normal_error_deg(plain[0], gt, faces).mean()),
               "normals": float(normal_error_deg(chosen, gt, faces).mean()),
               "edges_plain": float(edge_distortion(plain[0], gt, faces).mean()),
               "edges": float(edge_distortion(chosen, gt, faces).mean())}
        if with_mirror:
            averaged = MirrorAveraged(model)
            row["mirror"] = float(pmd(averaged(d, tg)[0], gt))
            row["mirror_corrected"] = float(pmd(self_correct(averaged, d, tg)[0], gt))
        rows.append(row)
    return rows


def tables(name: str, split: str, rows: list[dict]) -> tuple[list[str], list[str], list[str]]:
    """(the alpha row, the summary row, the family rows) of one checkpoint and split."""
    plain, chosen = np.array([r["plain"] for r in rows]), np.array([r[ALPHA] for r in rows])
    gain = (plain - chosen) * 1e4
    lo, hi = bootstrap_ci(gain)
    sweep = [f"| {name} {split} | {plain.mean() * 1e4:.2f} | "
             + " | ".join(f"{mean(rows, a) * 1e4:.2f}" for a in ALPHAS) + f" | {mean(rows, 'unturned') * 1e4:.2f} |"]
    mirrored = (f" | {mean(rows, 'mirror') * 1e4:.2f} | {mean(rows, 'mirror_corrected') * 1e4:.2f}"
                if "mirror" in rows[0] else " | - | -")
    summary = [f"| {name} {split} | {plain.mean() * 1e4:.2f} | {chosen.mean() * 1e4:.2f} "
               f"| {gain.mean():+.2f} [{lo:+.2f}, {hi:+.2f}] | {(gain > 0).sum()} of {len(gain)} "
               + target_kind_cells(rows, "plain", ALPHA) +
               f"| {mean(rows, 'normals_plain'):.1f} -> {mean(rows, 'normals'):.1f} "
               f"| {mean(rows, 'edges_plain'):.3f} -> {mean(rows, 'edges'):.3f}{mirrored} |"]
    families = family_rows(f"{name} {split}", rows, ("plain", ALPHA))
    return sweep, summary, families


def main(names: list[str]) -> None:
    torch.set_num_threads(2)
    start = time.time()
    sweeps, summaries, families, bodies, costs, human = [], [], [], [], [], None
    for name in names:
        model, payload = load_model(shipped(name))
        domain = domain_of(payload)
        for split in ("seen", "unseen"):
            s, m, f = tables(name, split, split_rows(model, split, domain, with_mirror=domain == "human"))
            sweeps += s
            summaries += m
            families += f
        if domain == "human":
            human = name
            bodies += [f"| {label} | {p['pmd'] * 1e4:.2f} | {r['pmd'] * 1e4:.2f} "
                       f"| {p['pmd'] / p['no_motion_pmd']:.3f} -> {r['pmd'] / r['no_motion_pmd']:.3f} "
                       f"| {p['normal_error_deg']:.1f} -> {r['normal_error_deg']:.1f} |"
                       for label, p, r in body_pairs(model, name, self_correct=True)]
            costs = cost_rows(model, COST_FRAMES, COST_ROUNDS, self_correct=True)
    text = [
        "# Self-correction: each checkpoint plain and with its self-transfer error partly taken off",
        "",
        f"`python benchmarks/self_correct.py {' '.join(names)}`; {SAMPLES} samples per split (the release "
        f"evaluation's), torch {torch.__version__}, {torch.get_num_threads()} threads, {cpu_model()}, "
        f"{(time.time() - start) / 60:.1f} min. PMD x 1e-4.",
        "",
        f"PMD against alpha, the share of the self-transfer's error taken off (each vertex's turned by "
        f"its neighbourhood's rotation; *unturned*: alpha = {ALPHA} without the rotations). Alpha is "
        f"chosen on the first row alone (the human's seen split); the package uses alpha = {ALPHA}.",
        "",
        "| checkpoint, split | plain | " + " | ".join(f"alpha {a}" for a in ALPHAS) + f" | unturned {ALPHA} |",
        "|---|---" + "|---" * len(ALPHAS) + "|---|",
        *sweeps,
        "",
        f"At alpha = {ALPHA}: gain is plain minus corrected per sample, mean [95% bootstrap interval]; "
        "targets posed and at rest (PMD); mean face-normal error (degrees) and edge distortion; "
        "for the human also mirror averaging alone and mirror averaging self-corrected "
        "(the self-transfer mirror-averaged too).",
        "",
        "| checkpoint, split | plain | corrected | gain | samples better | posed targets | targets at rest "
        "| normals | edge distortion | mirror-averaged | both |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *summaries,
        "",
        f"Each family's PMD over its no-motion PMD, plain and corrected (alpha = {ALPHA}):",
        "",
        "| checkpoint, split: family | samples | plain | corrected |",
        "|---|---|---|---|",
        *families,
    ]
    if bodies:
        text += ["", f"{human}: target bodies (seen split, 32 samples; plain from eval.json, the same samples), "
                 f"alpha = {ALPHA}:", "",
                 "| target body | plain | corrected | ratio to no motion | normals (degrees) |",
                 "|---|---|---|---|---|", *bodies,
                 "", f"{human}: what it costs, `transfer` of {COST_FRAMES} SMPL-sized driving frames "
                 f"(N1 = 6,890), ms per output frame, medians of {COST_ROUNDS} rounds in turns:", "",
                 "| N2 | plain | self-corrected | ratio |", "|---|---|---|---|", *costs]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    main(sys.argv[1:] or ["lart_small", "quadruped_small", "hand_small"])
