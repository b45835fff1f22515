"""A small Transformer over the frames' pose codes (our choice; the paper is silent).

Tokens are frames: each of the T driving frames contributes its pose code (with its
temporal embedding, paper 3.1), and self-attention lets every frame see the others
before the codes are copied to the target vertices.

Glossary:
    B  batch    T  frames    C channels
"""

from __future__ import annotations

import torch
from torch import nn


class TemporalTransformer(nn.Module):
    """Pre-norm Transformer encoder over (B, T, C) tokens, or the identity.

    Pre-norm with no final norm keeps the residual stream on the scale of the max-pooled
    code, so at ``use_temporal=False`` and ``True`` the decoder sees inputs of one scale.

    Args:
        channels: C, the token width.
        layers: number of encoder layers (0 or ``enabled=False`` gives the identity).
        heads: attention heads, must divide C.
        ff_mult: feed-forward width as a multiple of C.
        dropout: dropout probability inside the layers.
        enabled: False makes ``forward`` the identity (no parameters).
    """

    def __init__(self, channels: int, layers: int = 1, heads: int = 4, ff_mult: int = 2,
                 dropout: float = 0.0, enabled: bool = True) -> None:
        super().__init__()
        self.encoder = None
        if enabled and layers > 0:
            layer = nn.TransformerEncoderLayer(
                d_model=channels, nhead=heads, dim_feedforward=ff_mult * channels,
                dropout=dropout, activation="gelu", batch_first=True, norm_first=True,
            )
            # enable_nested_tensor only helps padded batches; we never pad.
            self.encoder = nn.TransformerEncoder(layer, num_layers=layers,
                                                 enable_nested_tensor=False)

    def forward(self, codes: torch.Tensor) -> torch.Tensor:
        """Mix information across frames.

        Args:
            codes: FloatTensor of shape (B, T, C), one token per frame.

        Returns:
            FloatTensor of shape (B, T, C).
        """
        if self.encoder is None:
            return codes
        return self.encoder(codes)  # (B, T, C)
