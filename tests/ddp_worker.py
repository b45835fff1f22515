"""Run by tests/test_distributed.py under torchrun: train a tiny model, dump this rank's weights.

Usage: python -m torch.distributed.run --standalone --nproc_per_node 2 tests/ddp_worker.py RUN DUMP
"""
import os
import sys

import torch

from lart_mini.network.config import LARTConfig
from lart_mini.pipeline.training import TrainConfig, train_model

from helpers import TINY

# Phase 1 only (phase2_start=1): no per-sample random alpha, so two ranks of B=1 must match
# one process of B=2 up to float rounding.
CONFIG = TrainConfig(steps=3, batch_size=1, lr=1e-2, phase2_start=1.0, log_every=1, checkpoint_every=10,
                     device="cpu")

if __name__ == "__main__":
    torch.set_num_threads(1)
    # float64: an equivalence test must not hinge on one CPU's float32 rounding, which Adam
    # (dividing by the gradient's own size) amplifies to ~lr within three steps
    torch.set_default_dtype(torch.float64)
    run, dump = sys.argv[1], sys.argv[2]
    model, _ = train_model(LARTConfig(**TINY), CONFIG, run, progress=False)
    torch.save(model.state_dict(), os.path.join(dump, f"rank{os.environ['RANK']}.pt"))
