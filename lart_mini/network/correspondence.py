"""The soft correspondence a trained LART has learned, read out of its cross-attention.

LART is never given a correspondence: row n of the attention weights is
target vertex n's distribution over driving vertices, and that is one. These read-outs
serve the notebooks and tests; `LART.forward` does not call them.

Glossary: B batch, N1 driving vertices, N2 target vertices, K attention keys, C channels.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from .inputs import check_frame

if TYPE_CHECKING:  # model.py imports this module; the type is for the signatures only
    from .model import LART


def _features(model: LART, xyz: torch.Tensor) -> torch.Tensor:
    """(B, N, C) per-vertex encoder features of one mesh (B, N, 3), its norms surface-weighted as in `forward`."""
    return model.encoder(xyz, model.surface_weights(xyz))


@torch.no_grad()
def correspondence(model: LART, driving_frame: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Soft correspondence of one driving frame over ALL its vertices, for SMALL meshes.

    No ``max_keys`` subsample, so it is what ``forward`` uses only when N1 <= max_keys;
    `key_correspondence` gives the one it uses always. Memory is B * N2 * N1 floats.

    Args:
        model: a LART with ``config.use_attention``.
        driving_frame: FloatTensor of shape (B, N1, 3), metres.
        target: FloatTensor of shape (B, N2, 3), metres.

    Returns:
        FloatTensor of shape (B, N2, N1); rows sum to 1.
    """
    check_frame(model.config, "correspondence", driving_frame, target)
    return model.attention.weights(_features(model, target), _features(model, driving_frame))


@torch.no_grad()
def key_correspondence(model: LART, driving_frame: torch.Tensor,
                       target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The soft correspondence `forward` really computes: over the frame's attention keys.

    Above ``max_keys`` driving vertices the keys are the farthest-point subsample
    (`CrossAttention.select_keys`); at or below it, every driving vertex.

    Args:
        model: a LART with ``config.use_attention``.
        driving_frame: FloatTensor of shape (B, N1, 3), metres.
        target: FloatTensor of shape (B, N2, 3), metres.

    Returns:
        (weights, keys): FloatTensor of shape (B, N2, K), rows summing to 1, and
        LongTensor of shape (B, K), the driving vertex behind each key;
        K = min(N1, max_keys).
    """
    check_frame(model.config, "key_correspondence", driving_frame, target)
    B, N1, _ = driving_frame.shape
    keys = model.attention.key_indices(driving_frame)  # (B, K), or None for every vertex
    if keys is None:
        keys = torch.arange(N1, device=driving_frame.device).expand(B, N1)
    features = _features(model, driving_frame)  # (B, N1, C)
    chosen = features.gather(1, keys[..., None].expand(-1, -1, features.shape[-1]))  # (B, K, C)
    return model.attention.weights(_features(model, target), chosen), keys
