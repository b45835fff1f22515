"""Would other settings of the rigid refinement help the quadruped and the hand? A grid on their seen splits.

`benchmarks/rigid.py` chose the package's setting on the human's seen split; on the quadruped
and the hand that setting lowers the face-normal error but not PMD. This grid asks whether a
setting of their own would, on each domain's seen split (seed 1, not the release's samples;
20 rounds): a stronger pull towards the model's answer (weight) and finer patches.

Run: python benchmarks/rigid_other_domains.py   (a few minutes on 2 cores). Writes
benchmarks/rigid_other_domains.md.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model, shipped
from lart_mini.pipeline.rigid import ITERATIONS, RigidRefiner

SAMPLES = 32
WEIGHTS, PATCHES = (75.0, 300.0, 1200.0, 4800.0), (256, 1024)
OUT = Path(__file__).with_suffix(".md")


@torch.no_grad()
def grid(name: str, domain: str) -> list[str]:
    """Table rows: PMD x 1e-4 and face-normal error of the plain answer and of each setting."""
    model, _ = load_model(shipped(name))
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=SAMPLES, seed=1, domain=domain))
    got = {}
    for i in range(SAMPLES):
        t = TripletDataset.tensors(ds.triplet(i))
        tg, gt, faces = t["target"], t["ground_truth"], t["target_faces"]
        plain = model(t["driving"][None], tg[None])[0]
        answers = {"plain": plain, **{(w, m): RigidRefiner(tg, faces, w, ITERATIONS, m)(plain)
                                      for w in WEIGHTS for m in PATCHES}}
        for key, x in answers.items():
            got.setdefault(key, []).append((float(pmd(x, gt)) * 1e4, float(normal_error_deg(x, gt, faces).mean())))
    rows = []
    for key, values in got.items():
        p, normals = np.mean(values, axis=0)
        label = "plain" if key == "plain" else f"weight {key[0]:g}, {key[1]} patches"
        rows.append(f"| {name} | {label} | {p:.3f} | {normals:.2f} |")
    return rows


def main() -> None:
    torch.set_num_threads(2)
    start = time.time()
    rows = grid("quadruped_small", "quadruped") + grid("hand_small", "hand")
    text = ["# Rigid refinement on the quadruped and the hand: a grid on their own seen splits", "",
            f"`python benchmarks/rigid_other_domains.py`; {SAMPLES} seen samples per domain (seed 1), "
            f"{ITERATIONS} rounds, torch {torch.__version__}, {torch.get_num_threads()} threads, {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. PMD x 1e-4; mean face-normal error in degrees.", "",
            "| checkpoint | setting | PMD | normals |", "|---|---|---|---|", *rows]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    main()
