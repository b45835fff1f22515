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

import torch

from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.checkpoint import load_model, shipped
from lart_mini.pipeline.rigid import ITERATIONS
from rigid import grid_rows  # benchmarks/rigid.py, beside this script: the same grid as the human's choice

SAMPLES = 32
WEIGHTS, PATCHES = (75.0, 300.0, 1200.0, 4800.0), (256, 1024)
OUT = Path(__file__).with_suffix(".md")


def main() -> None:
    torch.set_num_threads(2)
    start = time.time()
    rows = [row for name, domain in (("quadruped_small", "quadruped"), ("hand_small", "hand"))
            for row in grid_rows(load_model(shipped(name))[0], name, SAMPLES, WEIGHTS, PATCHES, (ITERATIONS,),
                                 domain=domain)]
    text = ["# Rigid refinement on the quadruped and the hand: a grid on their own seen splits", "",
            f"`python benchmarks/rigid_other_domains.py`; {SAMPLES} seen samples per domain (seed 1), "
            f"{ITERATIONS} rounds, torch {torch.__version__}, {torch.get_num_threads()} threads, {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. PMD x 1e-4; mean face-normal error in degrees; edge "
            "distortion |length / true length - 1|. (the package's): the setting chosen on the human.", "",
            "| checkpoint | setting | PMD | normals | edge distortion |", "|---|---|---|---|---|", *rows]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    main()
