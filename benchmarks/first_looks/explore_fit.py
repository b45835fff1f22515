"""First look (session 30): does a shipped model fit its own exploring training samples as well as the seen families'?

PMD of `name` and of no motion (the target left as it is) on `n` train-split samples (seed
12345, targets at rest half the time): seen families only (`explore_prob` 0), then
exploring motions only (`explore_prob` 1). Run with the models shipped before session 30:

    python benchmarks/first_looks/explore_fit.py lart_small_v17 human 64
    python benchmarks/first_looks/explore_fit.py quadruped_small_v6 quadruped 64

What it printed is in benchmarks/explore_mild.md (it led to `TripletConfig.explore_mild`).
"""
import sys
import time

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model, shipped

torch.set_num_threads(2)
name, domain, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
model, _ = load_model(shipped(name))
model.eval()
for label, explore in (("train, seen families", 0.0), ("train, exploring motions", 1.0)):
    ds = TripletDataset(TripletConfig(split="train", frames=3, length=n, seed=12345, domain=domain,
                                      explore_prob=explore, target_rest_prob=0.5))
    rows, start = [], time.time()
    for i in range(n):
        t = TripletDataset.tensors(ds.triplet(i))
        with torch.no_grad():
            pred = model(t["driving"][None], t["target"][None])[0]
        still = t["target"][None].expand_as(t["ground_truth"])
        rows.append((float(pmd(pred, t["ground_truth"])), float(pmd(still, t["ground_truth"]))))
    a = np.array(rows) * 1e4
    print(f"{name} {label}: PMD {a[:, 0].mean():.2f}, no motion {a[:, 1].mean():.2f}, "
          f"ratio {a[:, 0].mean() / a[:, 1].mean():.3f} ({time.time() - start:.0f} s)", flush=True)
