"""Counting the model's arithmetic from its layer sizes, and the machine's matrix-multiply rate.

``model_flops`` is what `lart-mini bench` divides by the measured time to get the
achieved GFLOP/s; ``matmul_rate`` is the roofline it is compared against. A FLOP here
is one multiply or one add, so a multiply-accumulate counts 2 (as torch.profiler does).
Element-wise work (norms, ReLU, softmax) is left out: it is memory-bound, not counted.

Glossary:
    T  frames    N1 driving vertices    N2 target vertices    K keys attended
    C  channels  D  key width
"""
from __future__ import annotations

import time

import torch

from lart_mini.network.config import LARTConfig


def _mlp(sizes: tuple[int, ...]) -> int:
    """Multiply-accumulates per row of a chain of Linear layers."""
    return sum(a * b for a, b in zip(sizes[:-1], sizes[1:]))


def model_flops(config: LARTConfig, n1: int, n2: int, frames: int) -> dict[str, int]:
    """FLOPs of one forward pass of LART on one (T, N1, 3) window and an (N2, 3) target.

    Returns:
        {"encoder", "temporal", "attention", "decoder", "total"}: FLOPs (int) of the
        matrix multiplies in each part, for the whole window (not per frame).
    """
    C, T = config.channels, frames
    encoder_row = _mlp((3, *config.encoder_widths, C))
    out = {"encoder": 2 * T * n1 * encoder_row, "temporal": 0, "attention": 0}
    if config.use_temporal:
        ff = config.temporal_ff_mult * C
        per_layer = T * (4 * C * C + 2 * C * ff) + 2 * T * T * C  # projections + T x T attention
        out["temporal"] = 2 * config.temporal_layers * per_layer
    if config.use_attention:
        K, D = min(n1, config.max_keys), config.key_dim
        out["encoder"] += 2 * n2 * encoder_row                      # the target, once
        out["attention"] = 2 * (n2 * C * D                          # queries, once
                                + T * K * C * (D + C)               # keys and values per frame
                                + T * n2 * K * (D + C))             # q k^T and weights @ v
    widths = config.decoder_channels
    decoder_row = _mlp((C + 3, *widths)) + 3 * sum(w * w for w in widths) + widths[-1] * 3
    spadain = 3 * 2 * 3 * sum(widths)  # gamma and beta from xyz, 3 SPAdaINs a block, once
    out["decoder"] = 2 * (T * n2 * decoder_row + n2 * spadain)
    out["total"] = sum(out.values())
    return out


def matmul_rate(size: int = 2048, repeats: int = 5, device: str | torch.device = "cpu") -> float:
    """Measured fp32 matrix-multiply rate (GFLOP/s) of a size x size product on `device`."""
    a = torch.randn(size, size, device=device)
    b = torch.randn(size, size, device=device)
    sync = torch.cuda.synchronize if torch.device(device).type == "cuda" else (lambda: None)
    for _ in range(2):  # warm up the BLAS threads / CUDA kernels
        a @ b
    sync()
    start = time.perf_counter()
    for _ in range(repeats):
        a @ b
    sync()
    return 2 * size**3 * repeats / (time.perf_counter() - start) / 1e9
