"""How `transfer` cuts a sequence of any length into windows and blends them where they overlap.

The temporal Transformer sees `window` frames at a time; windows step by `window - overlap`
frames, the last one flush with the end, and each frame's pose code is the weighted mean of the
codes of the windows that hold it (linear ramps over the shared frames), so there is no seam.
Each frame is encoded once and decoded once (`encode_driving`, `transfer_encoded`): only the
temporal mixing runs per window.

Dimensions: B batch, T frames, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

import torch

from lart_mini.network.cache import EncodedFrames
from lart_mini.network.model import LART

#: Driving frames encoded in one call by `transfer`. Each frame's farthest-point sampling of
#: its attention keys is 256 small sequential steps, so the steps' fixed cost is shared by
#: every frame of a call: 9 SMPL-sized frames at once took 30 ms on the 2-core EPYC,
#: 3 at a time 52 ms. The memory is that of a vertex chunk of these frames (16 MB at 1,024).
ENCODE_FRAMES = 16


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


def encode_driving(model: LART, driving: torch.Tensor, frames_per_pass: int, vertex_chunk: int) -> EncodedFrames:
    """Each frame's own work for checked, centred driving frames (B, T, N1, 3), in chunks so memory stays that of a chunk."""
    per_call = max(frames_per_pass, ENCODE_FRAMES)
    return EncodedFrames.cat([model.encode_frames(driving[:, s:s + per_call], vertex_chunk)
                              for s in range(0, driving.shape[1], per_call)])


def transfer_encoded(model: LART, frames: EncodedFrames, target: torch.Tensor, window: int, overlap: int,
                     frames_per_pass: int, vertex_chunk: int) -> torch.Tensor:
    """`transfer` of encoded driving frames (`encode_driving`) onto a checked, centred target (B, N2, 3),
    metres: (B, T, N2, 3)."""
    B, T = frames.pooled.shape[:2]
    device, dtype = target.device, target.dtype
    length = min(window, T)  # every window has this length (the last is flush with the end)
    prepared = model.prepare_target(target, chunk=vertex_chunk)
    # The temporal mixing, window by window, blended into one code per frame: (B, T, C).
    codes = torch.zeros(B, T, model.config.channels, device=device, dtype=dtype)
    weight = torch.zeros(T, device=device, dtype=dtype)
    for s in window_starts(T, window, window - overlap):
        w = window_weights(T, s, s + length, overlap).to(device, dtype)
        codes[:, s:s + length] += w[None, :, None] * model.window_codes(frames.frames(s, s + length))
        weight[s:s + length] += w
    codes /= weight[None, :, None]
    out = torch.empty(B, T, target.shape[1], 3, device=device, dtype=dtype)
    for s in range(0, T, frames_per_pass):
        e = min(s + frames_per_pass, T)
        out[:, s:e] = model.decode_in_chunks(frames.frames(s, e), prepared, codes[:, s:e], vertex_chunk)
    return out
