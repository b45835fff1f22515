"""Which batch each training step gets: a pure function of (seed, step), made here or in workers.

Phase 1 draws contiguous windows, phase 2 windows with skipped frames (`TrainConfig`).
Rank r of W trains on samples (step * W + r) * B ... + B - 1, its own shard of the
procedural data. Because a batch depends on its step alone, a run resumed at any step,
or fed by DataLoader workers, trains on the same batches (`training`).
"""
from __future__ import annotations

from dataclasses import replace

import torch

from data_gen.dataset import TripletConfig, TripletDataset

from .run_config import TrainConfig


def _datasets(tc: TrainConfig):
    base = TripletConfig(split="train", frames=tc.frames, driving_resolution=tc.resolution,
                         target_resolution=tc.resolution, target_rest_prob=tc.target_rest_prob, seed=tc.seed,
                         domain=tc.domain, explore_prob=tc.explore_prob, explore_mild=tc.explore_mild,
                         explore_sync=tc.explore_sync, driving_rest_prob=tc.driving_rest_prob)
    return TripletDataset(base), TripletDataset(replace(base, frame_step=tc.phase2_frame_step))


def batch_indices(step: int, batch_size: int, rank: int = 0, world: int = 1) -> list[int]:
    """Sample indices of a step on one rank: (step * world + rank) * B ... + B - 1."""
    first = (step * world + rank) * batch_size
    return list(range(first, first + batch_size))


def batch_for_step(dataset: TripletDataset, step: int, batch_size: int, rank: int = 0, world: int = 1) -> dict:
    """The batch of a step (indices from `batch_indices`, mod the split's length)."""
    items = [dataset[i % len(dataset)] for i in batch_indices(step, batch_size, rank, world)]
    return {k: torch.stack([it[k] for it in items]) for k in items[0]}


class StepBatches(torch.utils.data.Dataset):
    """The batches of steps `first` .. `last` - 1 in order, item i being step `first` + i's.

    Map-style, so a DataLoader's worker processes can make them ahead of the model: each
    batch is a pure function of its step, so the batches, and the weights trained on them,
    are the same whether they come from workers or from the training process.
    """

    def __init__(self, tc: TrainConfig, first: int, last: int, rank: int = 0, world: int = 1) -> None:
        self.phase1, self.phase2 = _datasets(tc)
        self.phase2_from = round(tc.phase2_start * tc.steps)
        self.tc, self.first, self.last, self.rank, self.world = tc, first, last, rank, world

    def __len__(self) -> int:
        return self.last - self.first

    def in_phase2(self, step: int) -> bool:
        """Whether `step` trains with phase 2's skipped frames and metric loss."""
        return step >= self.phase2_from and self.tc.frames >= 2

    def __getitem__(self, i: int) -> dict:
        if not 0 <= i < len(self):
            raise IndexError(i)
        step = self.first + i
        dataset = self.phase2 if self.in_phase2(step) else self.phase1
        return batch_for_step(dataset, step, self.tc.batch_size, self.rank, self.world)


def _batch_stream(source: StepBatches, workers: int):
    """`source`'s batches in order: made here (workers = 0) or by `workers` processes ahead of use."""
    if workers < 0:
        raise ValueError(f"data_workers must be >= 0, got {workers}")
    if workers == 0:
        return (source[i] for i in range(len(source)))
    # batch_size=None: items already are batches. Each worker makes whole batches, two ahead.
    return iter(torch.utils.data.DataLoader(source, batch_size=None, shuffle=False, num_workers=workers,
                                            prefetch_factor=2))
