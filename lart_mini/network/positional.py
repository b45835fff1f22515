"""Geometry-adaptive positional embedding (paper 3.1).

Each driving frame is summarised by a global pose code, the max over its vertices of
the encoder features; a learned temporal embedding tells the frames apart. The code is
then copied to every TARGET vertex, which is what lets N1 != N2: nothing downstream is
indexed by driving vertices.

Glossary:
    B  batch    T  frames    N1 driving vertices    N2 target vertices    C channels
"""

from __future__ import annotations

import torch
from torch import nn


class PoseCode(nn.Module):
    """Max-pooled pose code per driving frame plus a learned temporal embedding.

    Args:
        channels: C.
        max_frames: rows of the temporal embedding table.
        temporal_embedding: if False, the code is the max-pool alone (NPT).
    """

    def __init__(self, channels: int, max_frames: int, temporal_embedding: bool = True) -> None:
        super().__init__()
        self.max_frames = max_frames
        self.time = nn.Embedding(max_frames, channels) if temporal_embedding else None
        if self.time is not None:
            # Small init (as GPT's position table) so the code starts as NPT's max-pool.
            nn.init.normal_(self.time.weight, std=0.02)

    def forward(self, driving_features: torch.Tensor, frame_offset: int = 0) -> torch.Tensor:
        """Pool each frame over its vertices and add the embedding of its frame index.

        Args:
            driving_features: FloatTensor of shape (B, T, N1, C).
            frame_offset: index of the first frame, so frame t gets embedding row
                frame_offset + t (callers sliding a window may keep it 0 or shift it).

        Returns:
            FloatTensor of shape (B, T, C).
        """
        # Max over vertices: invariant to the driving mesh's vertex order and count.
        return self.add_time(driving_features.amax(dim=2), frame_offset)  # (B, T, C)

    def add_time(self, code: torch.Tensor, frame_offset: int = 0) -> torch.Tensor:
        """Add the temporal embedding to already pooled codes (B, T, C): frame t gets row frame_offset + t.

        The pooled code is a function of its frame alone; only this step knows the frame's
        place in a window.
        """
        T = code.shape[1]
        if self.time is not None:
            if frame_offset < 0 or frame_offset + T > self.max_frames:
                raise ValueError(f"frames {frame_offset}..{frame_offset + T - 1} outside the "
                                 f"temporal embedding (max_frames={self.max_frames})")
            t = torch.arange(frame_offset, frame_offset + T, device=code.device)  # (T,)
            code = code + self.time(t)  # (B, T, C)
        return code


def expand_to_target(code: torch.Tensor, num_target_vertices: int) -> torch.Tensor:
    """Copy each frame's code to every target vertex (a view, no memory copied).

    Args:
        code: FloatTensor of shape (B, T, C).
        num_target_vertices: N2.

    Returns:
        FloatTensor of shape (B, T, N2, C).
    """
    B, T, C = code.shape
    return code[:, :, None, :].expand(B, T, num_target_vertices, C)  # (B, T, N2, C)
