"""How `transfer` cuts a sequence of any length into windows and blends them where they overlap.

The temporal Transformer sees `window` frames at a time; windows step by `window - overlap`
frames, the last one flush with the end, and each frame's pose code is the weighted mean of the
codes of the windows that hold it (linear ramps over the shared frames), so there is no seam.

Dimensions: T frames.
"""
from __future__ import annotations

import torch


def window_starts(T: int, window: int, hop: int) -> list[int]:
    """First frames of the windows `transfer` slides over T frames: every `hop`, the last flush with the end."""
    starts = list(range(0, max(T - window, 0) + 1, hop))
    if starts[-1] + window < T:
        starts.append(T - window)  # a last window flush with the end
    return starts


def window_weights(T: int, s: int, e: int, overlap: int) -> torch.Tensor:
    """Blend weights (e - s,) of window [s, e) of T frames: rising and falling ramps over the
    `overlap` frames it shares with a neighbour, 1 elsewhere (`transfer` divides each frame's
    blended code by its total weight, which also covers a last window flush with the end)."""
    w = torch.ones(e - s)
    if overlap:
        ramp = torch.arange(1, overlap + 1, dtype=torch.float32) / (overlap + 1)
        if s > 0:
            w[:overlap] = ramp[: e - s]
        if e < T:
            w[-overlap:] = torch.minimum(w[-overlap:], ramp.flip(0))
    return w
