"""Training throughput: samples per second of one training step, data and model apart.

A step is "make the batch" (data_gen, numpy) then "loss, backward, Adam" (torch). The
model's share scales with the target vertices decoded (`TrainConfig.decode_vertices`,
`lart_mini.network.vertex_subset`), the data's does not. Measured on this machine, in one run, so
the rows compare with each other and with the fp32 GEMM rate measured beside them.

Glossary: B batch, S decoded target vertices.
"""
from __future__ import annotations

import time

import torch

from lart_mini.network.config import LARTConfig
from lart_mini.network.model import LART
from lart_mini.pipeline import training
from lart_mini.pipeline.batches import _datasets, batch_for_step
from .flops import matmul_rate


def training_throughput(decode_vertices=(0, 400), steps: int = 6, warmup: int = 2,
                        batch_size: int = 4, explore_prob: float = 0.5, seed: int = 0) -> list[dict]:
    """Median seconds per step (data, model) of the shipped recipe for each S, at this thread count.

    Each row trains a fresh CPU-default LART on the same batches (phase 1 and phase 2
    steps alternate, so the metric loss's second decode is in the mean).

    Returns:
        rows {"decode_vertices", "data_s", "model_s", "step_s", "samples_per_s"}; seconds
        per step, samples = windows of `TrainConfig.frames` frames.
    """
    tc = training.TrainConfig(batch_size=batch_size, explore_prob=explore_prob, seed=seed)
    phase1, phase2 = _datasets(tc)
    data_times, batches = [], []
    for step in range(warmup + steps):
        start = time.perf_counter()
        batches.append(batch_for_step(phase2 if step % 2 else phase1, step, batch_size))
        data_times.append(time.perf_counter() - start)
    data_s = _median(data_times[warmup:])
    rows = []
    for S in decode_vertices:
        torch.manual_seed(seed)
        model = LART(LARTConfig())
        optim = torch.optim.Adam(model.parameters(), lr=tc.lr)
        generator = torch.Generator().manual_seed(seed + 1)
        times = []
        for step, batch in enumerate(batches):
            start = time.perf_counter()
            terms = training.training_loss(model, batch, step % 2 == 1, generator, S)
            optim.zero_grad(set_to_none=True)
            terms["total"].backward()
            optim.step()
            times.append(time.perf_counter() - start)
        model_s = _median(times[warmup:])
        rows.append({"decode_vertices": S, "data_s": data_s, "model_s": model_s, "step_s": data_s + model_s,
                     "samples_per_s": batch_size / (data_s + model_s)})
    return rows


def _median(values: list[float]) -> float:
    return float(torch.tensor(values).median())


def measure(decode_vertices=(0, 400), steps: int = 6) -> dict:
    """`training_throughput` and the GEMM rate, for the bench and `lart-mini bench-train`."""
    return {"rows": training_throughput(decode_vertices, steps=steps), "matmul_gflops": matmul_rate(),
            "threads": torch.get_num_threads()}


def throughput_markdown(result: dict) -> str:
    """A `measure` result as a markdown table, each row's speed-up over the first."""
    rows = result["rows"]
    first = rows[0]["samples_per_s"]
    lines = ["| decoded target vertices | data s/step | model s/step | samples/s | vs first row |",
             "|---|---|---|---|---|"]
    lines += [f"| {'all' if r['decode_vertices'] == 0 else r['decode_vertices']} | {r['data_s']:.3f} "
              f"| {r['model_s']:.3f} | {r['samples_per_s']:.2f} | x{r['samples_per_s'] / first:.2f} |" for r in rows]
    lines.append(f"\nB = 4 windows of 3 frames, 1,200-vertex bodies; fp32 GEMM rate in the same run "
                 f"{result['matmul_gflops']:.0f} GFLOP/s; {result['threads']} threads.")
    return "\n".join(lines)
