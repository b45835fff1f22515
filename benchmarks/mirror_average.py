"""How much does mirror averaging buy? Each shipped symmetric checkpoint, plain and mirror-averaged.

Mirror averaging (`lart_mini.pipeline.mirror`) transfers the inputs and their left-right
mirror images and averages the two answers. For each checkpoint, on the release
evaluation's samples (the first 128 of the seen and unseen splits, seed 0: the plain
figures equal the checkpoint's eval.json), it reports PMD plain and averaged, the paired
gain per sample with a 95% bootstrap interval, how many samples improve, the face-normal
error, and each family's ratio to no motion. For the human also the 6,890-vertex target
and the bodies that are not the template's own (32 samples each), against eval.json.

Decide on the seen split; the unseen split and the bodies are reported, never chosen on.

Run: python benchmarks/mirror_average.py [checkpoint ...]   (default lart_small and
quadruped_small; about 10 minutes on 2 cores). Writes benchmarks/mirror_average.md.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.meshes.surface import normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import domain_of, load_model, shipped
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.mirror import check_symmetric, mirror
from release_pairs import body_pairs, family_rows  # benchmarks/release_pairs.py, beside this script

SAMPLES = 128
OUT = Path(__file__).with_suffix(".md")


@torch.no_grad()
def split_rows(model, split: str, domain: str) -> list[dict]:
    """Per sample: family, PMD (m^2) and normal error (deg) plain, averaged and with no motion."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=SAMPLES, seed=0, domain=domain))
    rows = []
    for i in range(SAMPLES):
        trip = ds.triplet(i)
        t = TripletDataset.tensors(trip)
        d, tg, gt, faces = t["driving"][None], t["target"][None], t["ground_truth"], t["target_faces"]
        plain = model(d, tg)[0]  # the samples are centred, so the mirror plane x = 0 passes through them
        averaged = (plain + mirror(model(mirror(d), mirror(tg)))[0]) / 2
        still = tg.expand_as(gt[None])[0]
        rows.append({"family": trip.info["family"], "plain": float(pmd(plain, gt)), "mirror": float(pmd(averaged, gt)),
                     "still": float(pmd(still, gt)),
                     "normals_plain": float(normal_error_deg(plain, gt, faces).mean()),
                     "normals_mirror": float(normal_error_deg(averaged, gt, faces).mean())})
    return rows


def split_table(name: str, split: str, rows: list[dict]) -> list[str]:
    plain, avg = np.array([r["plain"] for r in rows]), np.array([r["mirror"] for r in rows])
    gain = (plain - avg) * 1e4
    lo, hi = bootstrap_ci(gain)
    lines = [f"| {name} {split} | {plain.mean() * 1e4:.2f} | {avg.mean() * 1e4:.2f} | {gain.mean():+.2f} [{lo:+.2f}, {hi:+.2f}] "
             f"| {(gain > 0).sum()} of {len(gain)} | {np.mean([r['normals_plain'] for r in rows]):.1f} "
             f"| {np.mean([r['normals_mirror'] for r in rows]):.1f} |"]
    families = family_rows(f"{name} {split}", rows, ("plain", "mirror"))
    return lines, families


def main(names: list[str]) -> None:
    torch.set_num_threads(2)
    start = time.time()
    splits, families, bodies, human = [], [], [], None
    for name in names:
        model, payload = load_model(shipped(name))
        domain = domain_of(payload)
        check_symmetric(domain)
        for split in ("seen", "unseen"):
            s, f = split_table(name, split, split_rows(model, split, domain))
            splits += s
            families += f
        if domain == "human":
            human = name
            bodies += [f"| {label} | {p['pmd'] * 1e4:.2f} | {r['pmd'] * 1e4:.2f} "
                       f"| {r['pmd'] / r['no_motion_pmd']:.3f} | {p['normal_error_deg']:.1f} "
                       f"| {r['normal_error_deg']:.1f} |"
                       for label, p, r in body_pairs(model, name, mirror=True)]
    cpu = cpu_model()
    text = [
        "# Mirror averaging: each checkpoint plain and averaged with its mirror image",
        "",
        f"`python benchmarks/mirror_average.py {' '.join(names)}`; {SAMPLES} samples per split (the release "
        f"evaluation's), torch {torch.__version__}, {torch.get_num_threads()} threads, {cpu}, "
        f"{(time.time() - start) / 60:.1f} min. PMD x 1e-4. Gain: plain minus averaged per sample, "
        "mean [95% bootstrap interval]. Normals: mean face-normal error, degrees.",
        "",
        "| checkpoint, split | plain | mirror-averaged | gain | samples better | normals plain | normals averaged |",
        "|---|---|---|---|---|---|---|",
        *splits,
        "",
        "Each family's PMD over its no-motion PMD:",
        "",
        "| checkpoint, split: family | samples | plain | mirror-averaged |",
        "|---|---|---|---|",
        *families,
    ]
    if bodies:
        text += ["", f"{human}: target bodies (seen split, 32 samples; "
                 "plain from eval.json, the same samples):", "",
                 "| target body | plain | mirror-averaged | ratio to no motion | normals plain | normals averaged |",
                 "|---|---|---|---|---|---|", *bodies]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    main(sys.argv[1:] or ["lart_small", "quadruped_small"])
