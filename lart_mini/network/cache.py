"""Work that a sequence needs once, not once per window: each driving frame's, and the target's.

`LART.encode_frames` and `LART.prepare_target` fill these; `LART.latents` and `LART.decode`
read them, so `inference.transfer` encodes every frame once and the target once.

Glossary: B batch, T frames, N2 target vertices, K attended keys, C channels, D key width.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch

from .vertex_subset import gather_vertices


@dataclass
class EncodedFrames:
    """Each driving frame's own work (`LART.encode_frames`): nothing here depends on a window.

    Attributes:
        pooled: FloatTensor of shape (B, T, C), the max over vertices of the frame's features.
        keys: FloatTensor of shape (B, T, K, D), or None without attention.
        values: FloatTensor of shape (B, T, K, C), or None without attention.
    """

    pooled: torch.Tensor
    keys: torch.Tensor | None
    values: torch.Tensor | None

    def frames(self, start: int, stop: int) -> "EncodedFrames":
        """Frames start .. stop - 1 (views, no copy)."""
        cut = slice(start, stop)
        return EncodedFrames(self.pooled[:, cut], *(None if x is None else x[:, cut] for x in (self.keys, self.values)))

    @staticmethod
    def cat(parts: list["EncodedFrames"]) -> "EncodedFrames":
        """Join encodings of consecutive frame chunks along T."""
        join = lambda xs: None if xs[0] is None else torch.cat(xs, dim=1)  # noqa: E731
        return EncodedFrames(join([p.pooled for p in parts]), join([p.keys for p in parts]),
                             join([p.values for p in parts]))


@dataclass
class PreparedTarget:
    """The target's own work (`LART.prepare_target`), reused by every frame and window.

    Attributes:
        xyz: FloatTensor of shape (B, N2, 3), metres.
        weights: FloatTensor of shape (B, N2, 1) (surface shares), or None (vertex means).
        queries: FloatTensor of shape (B, N2, D), or None without attention.
        modulations: the decoder's SPAdaIN (scale, shift) pairs, each (B, 1, N2, width).
    """

    xyz: torch.Tensor
    weights: torch.Tensor | None
    queries: torch.Tensor | None
    modulations: list

    def subset(self, index: torch.Tensor, modulations: list | None = None) -> "PreparedTarget":
        """The same work restricted to target vertices `index` (B, S) (training decodes a subset).

        Surface shares are renormalised over the subset, so the norms' statistics estimate
        the whole surface's; features and queries were computed over the whole mesh.

        Args:
            modulations: the subset's modulations if the caller computed them (they are per
                vertex: `LART.prepare_target` makes them from the subset's coordinates, which is
                cheaper than gathering whole-mesh ones, forward and backward); None gathers these.
        """
        weights = None
        if self.weights is not None:
            weights = gather_vertices(self.weights, index)  # (B, S, 1)
            weights = weights / weights.sum(dim=1, keepdim=True)
        queries = None if self.queries is None else gather_vertices(self.queries, index)  # (B, S, D)
        if modulations is None:
            modulations = [tuple(tuple(gather_vertices(m, index) for m in pair) for pair in block)
                           for block in self.modulations]  # each (B, 1, S, width)
        return PreparedTarget(gather_vertices(self.xyz, index), weights, queries, modulations)
