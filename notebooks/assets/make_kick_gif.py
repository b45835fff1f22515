"""Writes kick_transfer.gif, the README's opening figure, with the shipped checkpoint.

    .venv/bin/python notebooks/assets/make_kick_gif.py [--force] [--out PATH]

Unseen split, sample 3 (a kick: a family no training sample contains), 30 frames: the
driving body on the left, the shipped `lart_small` moving the held-out target on the right.
Prints the sample's PMD, which the README's caption quotes.
"""
import sys
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini import load_pretrained, pmd, transfer
from lart_mini.meshes.export import export_gif
from lart_mini.network.losses import centre

SAMPLE, FRAMES, GAP = 3, 30, 0.9  # metres between the two bodies


def main(out: Path, force: bool) -> None:
    torch.set_num_threads(2)
    ds = TripletDataset(TripletConfig(split="unseen", frames=FRAMES, seed=0))
    trip = ds.triplet(SAMPLE)
    items = TripletDataset.tensors(trip)
    model = load_pretrained()
    pred = transfer(model, items["driving"], items["target"])  # (T, N2, 3), centred
    score = float(pmd(pred[None], centre(items["ground_truth"])[None]))
    driving = centre(items["driving"]).numpy()
    shift = np.array([GAP / 2, 0.0, 0.0])
    frames = np.concatenate([driving - shift, pred.numpy() + shift], axis=1)  # (T, N1 + N2, 3)
    faces = np.concatenate([items["driving_faces"].numpy(), items["target_faces"].numpy() + driving.shape[1]])
    out = export_gif(frames, faces, out, fps=15.0, force=force, size=2.5)
    print(f"{trip.info['family']}: PMD {score * 1e4:.1f} x 1e-4 -> {out}")


if __name__ == "__main__":
    args = sys.argv[1:]
    out = Path(args[args.index("--out") + 1]) if "--out" in args else Path(__file__).with_name("kick_transfer.gif")
    main(out, "--force" in args)
