"""Evaluation with NPT's protocol: PMD on the seen and unseen splits, beside the no-motion baseline.

PMD is the squared vertex error after centring prediction and ground truth on their
bounding-box centres, averaged over frames, vertices and xyz (an MSE, m^2; tables show it
x 1e-4). The no-motion baseline answers every frame with the target left as it is.
"""
from __future__ import annotations

import torch

from data_gen.dataset import TripletConfig, TripletDataset

from .inference import transfer
from .losses import pmd
from .model import LART


@torch.no_grad()
def evaluate(model: LART | None, split: str, samples: int = 128, frames: int = 3,
             resolution: str = "small", target_resolution: str | None = None,
             batch_size: int = 8, noise: float = 0.0, seed: int = 0,
             window: int | None = None, domain: str = "human") -> dict:
    """PMD (m^2) of `model` and of the no-motion baseline on the first `samples` of a split.

    Args:
        model: a LART (any variant), or None to score the no-motion baseline only.
        split: "seen" or "unseen" ("train" works too, for a training-set check).
        frames: T of each window.
        domain: the body domain of the samples (data_gen.domains).
        window: feed the model `window` frames at a time without overlap (1 for a
            single-frame model); None feeds each T-frame sample whole.

    Returns:
        {"split", "samples", "pmd", "no_motion_pmd"} with PMD values in m^2.
    """
    ds = TripletDataset(TripletConfig(
        split=split, frames=frames, driving_resolution=resolution,
        target_resolution=target_resolution or resolution, length=samples, noise=noise, seed=seed,
        domain=domain))
    device = next(model.parameters()).device if model is not None else torch.device("cpu")
    if model is not None:
        model.eval()
    total, baseline = 0.0, 0.0
    for start in range(0, samples, batch_size):
        items = [ds[i] for i in range(start, min(start + batch_size, samples))]
        driving = torch.stack([it["driving"] for it in items]).to(device)
        target = torch.stack([it["target"] for it in items]).to(device)
        gt = torch.stack([it["ground_truth"] for it in items]).to(device)
        n = len(items)
        # pmd averages over frames and vertices; weight each batch by its sample count
        baseline += float(pmd(target[:, None].expand_as(gt), gt)) * n
        if model is not None:
            pred = (model(driving, target) if window is None
                    else transfer(model, driving, target, window=window, overlap=0))
            total += float(pmd(pred, gt)) * n
    out = {"split": split, "samples": samples, "no_motion_pmd": baseline / samples}
    if model is not None:
        out["pmd"] = total / samples
    return out
