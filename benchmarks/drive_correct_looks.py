"""Two first looks at driving correction's reach, on seed-1 seen samples (not the release's), 64 each.

1. The human with the plain setting (no via rest, no rest driver, no refinement): plain against
   `transfer(drive_correct=True)`. Printed when run on a 2-core EPYC: 6.62 -> 7.05 x 1e-4,
   better on 20 of 64: the correction does not help the plain answer.
2. The quadruped: plain; via rest, self-corrected, rigidly refined; the same driving-corrected;
   via rest, self-corrected, not refined, driving-corrected. Printed: 3.541, 3.623, 3.616, 3.489
   x 1e-4. The last is what `drive_correct.py --domain quadruped --via-rest` then scores on
   128 samples and on the release's.

Run: python benchmarks/drive_correct_looks.py
"""
import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain
from lart_mini import load_pretrained, transfer
from lart_mini.network.losses import pmd
from lart_mini.pipeline.via_rest import rest_body


def samples(name: str, n: int = 64):
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=n, seed=1, domain=name))
    return map(TripletDataset.tensors, map(ds.triplet, range(n)))


@torch.no_grad()
def human_plain() -> None:
    model = load_pretrained()
    before, after = [], []
    for t in samples("human"):
        before.append(float(pmd(transfer(model, t["driving"], t["target"]), t["ground_truth"])) * 1e4)
        after.append(float(pmd(transfer(model, t["driving"], t["target"], drive_correct=True), t["ground_truth"])) * 1e4)
    before, after = np.array(before), np.array(after)
    print(f"human, plain: {before.mean():.2f} -> {after.mean():.2f}, better on {(after < before).sum()} of {len(before)}")


@torch.no_grad()
def quadruped() -> None:
    model, scale, rest = load_pretrained("quadruped_small"), domain("quadruped").scale, rest_body("quadruped")
    res = {"plain": [], "via rest, refined": [], "the same, driving-corrected": [],
           "via rest, not refined, driving-corrected": []}
    for t in samples("quadruped"):
        d, tg, gt = t["driving"], t["target"], t["ground_truth"]
        unrefined = dict(scale=scale, self_correct=True, via_rest=True, target_faces=t["target_faces"], rest=rest)
        refined = dict(unrefined, rigid=True)
        corrected = dict(drive_correct=True, driving_faces=t["driving_faces"])
        res["plain"].append(float(pmd(transfer(model, d, tg, scale=scale), gt)) * 1e4)
        res["via rest, refined"].append(float(pmd(transfer(model, d, tg, **refined), gt)) * 1e4)
        res["the same, driving-corrected"].append(float(pmd(transfer(model, d, tg, **corrected, **refined), gt)) * 1e4)
        res["via rest, not refined, driving-corrected"].append(
            float(pmd(transfer(model, d, tg, **corrected, **unrefined), gt)) * 1e4)
    for name, v in res.items():
        print(f"quadruped, {name}: {np.mean(v):.3f}")


if __name__ == "__main__":
    torch.set_num_threads(2)
    human_plain()
    quadruped()
