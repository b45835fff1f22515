"""Does smoothing the output help the surface? Laplacian and Taubin smoothing of the offsets.

For 32 samples of a split, the model's output offsets (output - target, per frame) are
smoothed over the target mesh's 1-rings: k steps of x -= lam * delta(x), delta the uniform
Laplacian coordinates (`lart_mini.network.losses.laplacian_coordinates`), Taubin adding a
step with mu after each. Prints PMD (x 1e-4), the face-normal error (degrees) and the edge
distortion per setting.

Run: python benchmarks/offset_smoothing.py [split] [checkpoint]   (about 30 s on one core;
defaults seen, lart_small). The README quotes its result for lart_small_v4.
"""
from __future__ import annotations

import sys

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini import load_pretrained
from lart_mini.meshes.surface import edge_distortion, normal_error_deg
from lart_mini.network.losses import laplacian_coordinates, pmd

SAMPLES = 32
#: name -> (steps, lam, mu); mu = 0 is plain Laplacian smoothing.
SETTINGS = {"none": (0, 0.5, 0.0),
            **{f"laplacian x{k}": (k, 0.5, 0.0) for k in (1, 2, 4)},
            **{f"taubin x{k}": (k, 0.5, -0.53) for k in (2, 4, 8, 16)}}


def smooth(offsets: torch.Tensor, faces: torch.Tensor, steps: int, lam: float, mu: float) -> torch.Tensor:
    """offsets (T, N, 3) metres, smoothed over faces (F, 3); the same shape."""
    for _ in range(steps):
        for weight in (lam, mu) if mu else (lam,):
            offsets = offsets - weight * laplacian_coordinates(offsets[None], faces)[0]
    return offsets


@torch.no_grad()
def main(split: str = "seen", checkpoint: str = "lart_small") -> None:
    torch.set_num_threads(1)
    model = load_pretrained(checkpoint)
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=SAMPLES, seed=0))
    scores = {name: [] for name in SETTINGS}  # name -> per-sample (PMD x 1e-4, degrees, distortion)
    for i in range(SAMPLES):
        t = TripletDataset.tensors(ds.triplet(i))
        target, gt, faces = t["target"], t["ground_truth"], t["target_faces"]
        offsets = model(t["driving"][None], target[None])[0] - target[None]  # (T, N, 3)
        for name, setting in SETTINGS.items():
            out = target[None] + smooth(offsets, faces, *setting)
            scores[name].append((float(pmd(out, gt)) * 1e4, float(normal_error_deg(out, gt, faces).mean()),
                                 float(edge_distortion(out, gt, faces).mean())))
    print(f"{checkpoint}, {split}, {SAMPLES} samples | PMD x 1e-4 | normals deg | edge distortion")
    for name, rows in scores.items():
        pmd_, normals, edges = np.mean(rows, axis=0)
        print(f"{name:>12} | {pmd_:10.3f} | {normals:11.3f} | {edges:.3f}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
