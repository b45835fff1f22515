"""Where does the quadruped's head look? Its cross-attention read against the true correspondence.

The shipped quadruped_small leaves head_turn's head unturned (benchmarks/quadruped_longer.md:
share 0.00 of a 43-degree turn). Its encoder is a per-vertex MLP of the coordinates (with
norms over the mesh), so a target vertex can only find its driving counterpart by features of
where it lies. This asks whether the attention finds the turned head at all, region by region
(each vertex's strongest skinning joint), for one driving frame at a time
(`LART.key_correspondence`: the weights over the attention keys that `forward` uses). The
same is measured for lart_small (the human) beside it:

- mass: the share of a target vertex's attention on driving keys of the same region;
- attended: the distance (cm) from the attention-weighted mean of the keys' positions to the
  true counterpart's (the driving vertex of the same template vertex); both meshes are data_gen's
  template at one resolution, so the counterpart is exact;
- nearest: the same distance for the driving vertex nearest the target vertex's own position
  (each mesh centred on its bounding box): what matching by place alone would give.
  attended near nearest, and far from 0, is a correspondence by place;
- carried: the distance (cm) from the target vertex to its counterpart (both centred): how far
  the motion and the two bodies' differences carry it, the answer's whole way.

Sets: the seen split's samples of seed 1 (as init_mix.py's), whole-range exploring motions of
the training distribution (training identities, seed 99, explore_mild 0, as
benchmarks/quadruped_longer.py's X), and the unseen families of the release's seed-0 samples
(reported only: nothing is chosen here).

Run: python benchmarks/head_attention.py [--samples 32] [--threads 1] [--model NAME | RUN/last.pt]
Appends to benchmarks/head_attention.md.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.network.losses import centre
from lart_mini.pipeline.checkpoint import CHECKPOINTS, domain_of, load_model

# beside this script
from release_pairs import append as append_lines
from quadruped_longer import explore_config
from where_errors import HUMAN_REGIONS, regions

OUT = Path(__file__).with_suffix(".md")
#: A partition of each domain's joints into regions (`where_errors.regions`: joints in none are the torso).
PARTS = {"human": HUMAN_REGIONS}
PARTS["quadruped"] = {
    "head": ("head",), "neck": ("neck1", "neck2"), "tail": ("tail1", "tail2", "tail3"), "torso": ("pelvis", "spine", "chest"),
    "front legs": tuple(f"{s}_{j}" for s in ("left", "right") for j in ("shoulder", "elbow", "wrist", "front_paw")),
    "hind legs": tuple(f"{s}_{j}" for s in ("left", "right") for j in ("hip", "knee", "hock", "hind_paw"))}
PARTS["hand"] = {"palm": ("wrist",), **{finger: tuple(f"{finger}_{j}" for j in ("mcp", "pip", "dip"))
                                          for finger in ("index", "middle", "ring", "pinky")},
                 "thumb": ("thumb_cmc", "thumb_mcp", "thumb_ip")}


def part_of_template(name: str) -> tuple[np.ndarray, list[str]]:
    """(N,) region index of each template vertex of the domain's small body (its strongest joint), and the region names."""
    tmpl = domain(name).template("small")
    masks = regions(torch.as_tensor(tmpl.weights.argmax(1)), tmpl.skeleton.names, PARTS[name])
    masks = {k: m for k, m in masks.items() if m.any()}  # the torso `regions` adds to a table that covers every joint
    stacked = torch.stack(list(masks.values())).numpy()  # (regions, N)
    assert (stacked.sum(0) == 1).all(), "PARTS must put every joint in one region"
    return stacked.argmax(0), list(masks)


def sample_rows(model, trip, part: np.ndarray) -> list[tuple]:
    """Per target vertex and frame: (region, mass on its region, attended cm, nearest cm, carried cm)."""
    it = TripletDataset.tensors(trip)
    rows = []
    inverse_d = np.argsort(trip.driving_perm)  # template vertex -> driving index
    counterpart = inverse_d[trip.target_perm]  # target index -> driving index of the same template vertex
    part_t, part_d = part[trip.target_perm], part[trip.driving_perm]  # (N2,), (N1,)
    target = centre(it["target"])  # (N2, 3)
    for t in range(it["driving"].shape[0]):
        frame = centre(it["driving"][t])  # (N1, 3)
        weights, keys = model.key_correspondence(frame[None], target[None])  # (1, N2, K), (1, K)
        w, k = weights[0], keys[0]
        same = torch.as_tensor(part_d[k.numpy()])[None, :] == torch.as_tensor(part_t)[:, None]  # (N2, K)
        mass = (w * same).sum(1)  # (N2,)
        true = frame[torch.as_tensor(counterpart)]  # (N2, 3)
        attended = (w @ frame[k] - true).norm(dim=1)
        nearest = frame[torch.cdist(target, frame).argmin(1)]  # (N2, 3)
        carried = (target - true).norm(dim=1)
        rows += list(zip(part_t, mass.tolist(), (100 * attended).tolist(), (100 * (nearest - true).norm(dim=1)).tolist(),
                         (100 * carried).tolist()))
    return rows


def table(model, sets: dict, part: np.ndarray, names: list[str]) -> list[str]:
    lines = ["| set | region | vertex-frames | mass on its region | attended (cm) | nearest by place (cm) | carried (cm) |",
             "|---|---|---|---|---|---|---|"]
    for label, trips in sets.items():
        rows = [r for trip in trips for r in sample_rows(model, trip, part)]
        a = np.array([r[1:] for r in rows])
        p = np.array([r[0] for r in rows])
        for k, name in enumerate(names):
            m = a[p == k]
            lines.append(f"| {label} | {name} | {len(m)} | {m[:, 0].mean():.2f} | {m[:, 1].mean():.1f} | "
                         f"{m[:, 2].mean():.1f} | {m[:, 3].mean():.1f} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", default="quadruped_small", help="a shipped name, or a run's checkpoint (.pt)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    start = time.time()
    model, payload = load_model(args.model if args.model.endswith(".pt") else CHECKPOINTS / f"{args.model}.pt")
    name = domain_of(payload)
    part, names = part_of_template(name)
    n = args.samples
    seen = TripletDataset(TripletConfig(split="seen", domain=name, seed=1, length=n))
    explore = TripletDataset(explore_config(name, n, 0.25))
    unseen = TripletDataset(TripletConfig(split="unseen", domain=name, seed=0, length=4 * n))
    by_family = {}
    for i in range(4 * n):
        trip = unseen.triplet(i)
        by_family.setdefault(trip.info["family"], [])
        if len(by_family[trip.info["family"]]) < n:
            by_family[trip.info["family"]].append(trip)
    sets = {"seen (seed 1)": [seen.triplet(i) for i in range(n)],
            "exploring (training identities, seed 99)": [explore.triplet(i) for i in range(n)],
            **{f"unseen: {f} (seed 0, reported)": v for f, v in sorted(by_family.items())}}
    lines = table(model, sets, part, names)
    append_lines(OUT, [
        f"## {args.model} ({name}): its attention against the true correspondence", "",
        f"`python benchmarks/head_attention.py --samples {n} --threads {args.threads} --model {args.model}`; "
        f"torch {torch.__version__}, "
        f"{args.threads} threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. Up to {n} samples a set, "
        "every frame; per target vertex of a region: the share of its attention on driving keys of the same "
        "region, the distance from the attention-weighted mean key position to its true counterpart, the same "
        "for the driving vertex nearest its own place, and the distance its counterpart lies from it (both "
        "meshes centred on their bounding boxes).", "", *lines, ""])
    print("\n".join(lines))


if __name__ == "__main__":
    main()
