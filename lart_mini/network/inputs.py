"""The model's input contract: what `LART.forward` and its correspondence methods accept.

One place, so `transfer`, training and the model check the same things and every bad
input raises an `InputError` that names the argument and what is wrong with it.

Glossary: B batch, T frames, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

import torch

from lart_mini.meshes.validate import InputError
from .config import LARTConfig


def shape_str(x: torch.Tensor) -> str:
    """A tensor's shape as an error message shows it, e.g. "(2, 3, 1200, 3)"."""
    return str(tuple(x.shape))


def check_inputs(config: LARTConfig, driving: torch.Tensor, target: torch.Tensor, frame_offset: int = 0) -> None:
    """Raise InputError naming what is wrong with a forward pass's inputs (nothing when right).

    driving: (B, T, N1, 3); target: (B, N2, 3); both finite floating point with one B;
    frame_offset: the window's first frame, within the temporal embedding's max_frames when
    the model (`config`) has one.
    """
    if driving.dim() != 4 or driving.shape[-1] != 3:
        raise InputError(f"driving must have shape (B, T, N1, 3), got {shape_str(driving)}")
    if target.dim() != 3 or target.shape[-1] != 3:
        raise InputError(f"target must have shape (B, N2, 3), got {shape_str(target)}")
    if driving.shape[0] != target.shape[0]:
        raise InputError(f"driving and target must have the same batch size B, got "
                         f"{shape_str(driving)} and {shape_str(target)}")
    if 0 in driving.shape or 0 in target.shape:
        raise InputError(f"empty input: driving {shape_str(driving)}, "
                         f"target {shape_str(target)}")
    if not (driving.is_floating_point() and target.is_floating_point()):
        raise InputError("driving and target must be floating point tensors")
    for name, x in (("driving", driving), ("target", target)):
        if not torch.isfinite(x).all():
            raise InputError(f"{name} holds NaN or inf coordinates")
    T = driving.shape[1]
    if config.temporal_embedding and not 0 <= frame_offset <= config.max_frames - T:
        raise InputError(f"frame_offset + T must be within max_frames="
                         f"{config.max_frames}, got frame_offset={frame_offset}, T={T}")


def check_frame(config: LARTConfig, method: str, driving_frame: torch.Tensor, target: torch.Tensor) -> None:
    """The correspondence methods' inputs: a model with attention, one (B, N1, 3) frame, a target (B, N2, 3)."""
    if not config.use_attention:
        raise InputError(f"{method} needs config.use_attention=True")
    if driving_frame.dim() != 3 or driving_frame.shape[-1] != 3:
        raise InputError(f"driving_frame must have shape (B, N1, 3), got {shape_str(driving_frame)}")
    check_inputs(config, driving_frame[:, None], target, 0)
