"""LART: the whole model, encoder -> pose code -> temporal mixing -> attention -> decoder.

Pipeline (paper sec. 3, Fig. 2), with the sizes of one call:

    driving (B, T, N1, 3) --encoder--> (B, T, N1, C) --max over N1 + time emb--> (B, T, C)
        --temporal Transformer--> (B, T, C) --copy to target vertices--> (B, T, N2, C)
    target (B, N2, 3) --encoder--> (B, N2, C) --queries--\
    Z = gamma * CrossAttention(target, driving) + pose code        (B, T, N2, C)
    output = SPAdaINDecoder(Z, target)                             (B, T, N2, 3)

``encode`` and ``decode`` are exposed so a caller can interpolate latents,
(1 - alpha) Z^1 + alpha Z^T, as the latent metric loss (paper eq. 3-4) and
interpolation at inference need.

Glossary:
    B  batch    T  frames    N1 driving vertices    N2 target vertices    C channels
"""

from __future__ import annotations

import torch
from torch import nn

from lart_mini.meshes.validate import InputError
from . import correspondence
from .attention import CrossAttention
from .cache import EncodedFrames, PreparedTarget
from .config import LARTConfig
from .decoder import SPAdaINDecoder
from .density import surface_weights
from .encoder import VertexEncoder
from .inputs import check_inputs, shape_str
from .positional import PoseCode, expand_to_target
from .streaming import chunks, decode_folded, encoder_statistics
from .temporal import TemporalTransformer
from .vertex_subset import gather_vertices


class LART(nn.Module):
    """Motion transfer from a driving sequence onto a target mesh, with no correspondence given.

    Vertex order is free on both sides: the output follows the target's order, and the
    driving meshes' order does not matter (up to float rounding). N1 and N2 may differ.

    Args:
        config: sizes and flags; ``None`` uses the CPU-sized defaults.
    """

    def __init__(self, config: LARTConfig | None = None) -> None:
        super().__init__()
        self.config = config = config if config is not None else LARTConfig()
        C = config.channels
        self.encoder = VertexEncoder(C, config.encoder_widths)
        self.pose_code = PoseCode(C, config.max_frames, config.temporal_embedding)
        self.temporal = TemporalTransformer(
            C, config.temporal_layers, config.temporal_heads, config.temporal_ff_mult,
            config.dropout, enabled=config.use_temporal,
        )
        self.attention = (CrossAttention(C, config.key_dim, config.attention_chunk, config.max_keys)
                          if config.use_attention else None)
        self.decoder = SPAdaINDecoder(C, config.decoder_channels, config.output)

    def check_inputs(self, driving: torch.Tensor, target: torch.Tensor, frame_offset: int = 0) -> None:
        """Raise InputError naming what is wrong with a forward pass's inputs (`inputs.check_inputs`)."""
        check_inputs(self.config, driving, target, frame_offset)

    def surface_weights(self, xyz: torch.Tensor) -> torch.Tensor | None:
        """Weights of the instance norms' statistics: (..., N, 1) surface shares, or None (vertex means).

        ``config.norm_weights = "density"`` makes every statistic over a mesh a surface
        integral (`density.surface_weights`), so how densely a region is meshed does not
        change the features; "vertex" is NPT's plain vertex average.
        """
        return surface_weights(xyz) if self.config.norm_weights == "density" else None

    def encode(self, driving: torch.Tensor, target: torch.Tensor,
               frame_offset: int = 0, index: torch.Tensor | None = None) -> torch.Tensor:
        """The per-vertex, per-frame latent Z, after attention and before decoding.

        Args:
            driving: FloatTensor of shape (B, T, N1, 3), the driving sequence in metres.
            target: FloatTensor of shape (B, N2, 3), the target mesh in metres.
            frame_offset: temporal-embedding index of the first frame (for windows).
            index: None for every target vertex, or LongTensor of shape (B, S): Z of those
                vertices only (training decodes a subset, `vertex_subset`). The target's
                features are still computed over the whole mesh, so they do not change.

        Returns:
            FloatTensor of shape (B, T, N2, C), or (B, T, S, C) with an index.
        """
        self.check_inputs(driving, target, frame_offset)
        prepared = self.prepare_target(target, index=index)  # (B, S, ...) with an index
        return self.latents(self.encode_frames(driving), prepared, frame_offset)

    def encode_frames(self, driving: torch.Tensor, chunk: int | None = None) -> EncodedFrames:
        """What depends on each driving frame alone: its pooled code and its attention keys and values.

        A sequence transferred in overlapping windows needs this once per frame, not once
        per window it falls in (`inference.transfer`).

        Args:
            driving: FloatTensor of shape (B, T, N1, 3), metres.
            chunk: None, or encode `chunk` vertices at a time (`streaming.encoder_statistics`):
                the same result up to float rounding, with no (B, T, N1, C) tensor; the
                features are then computed for the attention keys' vertices alone.
        """
        weights = self.surface_weights(driving)  # (B, T, N1, 1) or None
        if chunk is None:
            # Only the max over vertices (PoseCode's max-pool) and the key vertices' features
            # are read, so only those are normalised: the norm and ReLU are non-decreasing,
            # so the max of the features is the features of the last Linear's max.
            y, (mean, rstd) = self.encoder.last_layer(driving, weights)  # (B, T, N1, C), (B, T, 1, C) x 2
            # max, not amax: its backward writes the gradient at the argmax, where amax's
            # looks for ties over all of y (a bool mask, counted, multiplied: 3x the cost)
            top = y.max(dim=2, keepdim=True).values  # (B, T, 1, C)
            pooled = ((top - mean) * rstd).relu()[:, :, 0]  # (B, T, C)
            if self.attention is None:
                return EncodedFrames(pooled, None, None)
            features = ((self.attention.select_keys(y, driving) - mean) * rstd).relu()  # (B, T, K, C)
            return EncodedFrames(pooled, self.attention.to_k(features), self.attention.to_v(features))
        stats, pooled = encoder_statistics(self.encoder, driving, weights, chunk, with_max=True)  # pooled (B, T, C)
        if self.attention is None:
            return EncodedFrames(pooled, None, None)
        at_keys = self.attention.select_keys(driving, driving)  # (B, T, K, 3): the key vertices' coordinates
        features = self.encoder(at_keys, stats=stats)  # (B, T, K, C)
        return EncodedFrames(pooled, self.attention.to_k(features), self.attention.to_v(features))

    def prepare_target(self, target: torch.Tensor, queries: bool = True, chunk: int | None = None,
                       index: torch.Tensor | None = None) -> PreparedTarget:
        """What depends on the target alone, computed once for any number of frames and windows.

        Args:
            target: FloatTensor of shape (B, N2, 3), metres.
            queries: also encode the target for the attention's queries (decoding alone
                does not need them).
            chunk: None, or encode `chunk` vertices at a time (as `encode_frames`).
            index: None, or LongTensor of shape (B, S): the work for decoding those vertices
                only (`PreparedTarget.subset`), the features still over the whole mesh.
        """
        weights = self.surface_weights(target)  # (B, N2, 1) or None
        q = None
        if queries and self.attention is not None:
            if chunk is None:
                q = self.attention.to_q(self.encoder(target, weights))  # (B, N2, D)
            else:
                stats, _ = encoder_statistics(self.encoder, target, weights, chunk)
                q = torch.cat([self.attention.to_q(self.encoder(target[:, sl], stats=stats))
                               for sl in chunks(target.shape[1], chunk)], dim=1)  # (B, N2, D)
        if index is not None:  # the modulations are per vertex: made on the subset alone
            whole = PreparedTarget(target, weights, q, [])
            return whole.subset(index, self.decoder.modulations(gather_vertices(target, index)))
        return PreparedTarget(target, weights, q, self.decoder.modulations(target))

    def window_codes(self, frames: EncodedFrames, frame_offset: int = 0) -> torch.Tensor:
        """The pose codes (B, T, C) of a window of encoded frames: temporal embedding, then the Transformer."""
        return self.temporal(self.pose_code.add_time(frames.pooled, frame_offset))

    def latents(self, frames: EncodedFrames, target: PreparedTarget, frame_offset: int = 0,
                codes: torch.Tensor | None = None) -> torch.Tensor:
        """Z (B, T, N2, C) of encoded frames on a prepared target: `encode`'s, from cached parts.

        Args:
            codes: None for `window_codes(frames, frame_offset)` (the frames are one window), or
                the frames' pose codes (B, T, C) worked out otherwise (`transfer` blends the
                codes of overlapping windows).
        """
        codes = self.window_codes(frames, frame_offset) if codes is None else codes
        pose = expand_to_target(codes, target.xyz.shape[1])  # (B, T, N2, C)
        if self.attention is None:
            return pose
        return self.attention.attend(target.queries, frames.keys, frames.values, pose)  # (B, T, N2, C)

    def decode_in_chunks(self, frames: EncodedFrames, target: PreparedTarget, codes: torch.Tensor,
                         chunk: int, blend: torch.Tensor | None = None) -> torch.Tensor:
        """`decode(latents(frames, target, codes=codes), ...)`, `chunk` target vertices at a
        time, with the decoder's first Linear folded into the attention (`streaming.decode_folded`).

        Args:
            frames: the T frames' `encode_frames`. target: `prepare_target(target)`.
            codes: FloatTensor of shape (B, T, C), the frames' pose codes.
            chunk: target vertices per chunk.
            blend: None, or alphas (A,) for two frames: decode (1 - alpha) Z^1 + alpha Z^2
                (`inference.interpolate`).

        Returns:
            FloatTensor of shape (B, T, N2, 3) (B, A, N2, 3 with a blend), metres.
        """
        return decode_folded(self.decoder, self.attention, frames, target, codes, chunk, blend)

    def decode(self, z: torch.Tensor, target: torch.Tensor, index: torch.Tensor | None = None,
               prepared: PreparedTarget | None = None, fold: bool = False) -> torch.Tensor:
        """Decode latents onto the target.

        Args:
            z: FloatTensor of shape (B, T, N2, C), e.g. from :meth:`encode` or a blend
                of two of its frames (keep a T axis of 1 for a single latent); (B, T, S, C)
                with an index.
            target: FloatTensor of shape (B, N2, 3), metres.
            index: None, or LongTensor of shape (B, S): decode those target vertices only.
                Their surface shares are renormalised over the subset, so the norms'
                statistics estimate the whole surface's.
            prepared: `prepare_target(target)` (or its `subset(index)`, with no index here), to
                reuse its weights and modulations; `target` is then not read again.
            fold: decode with the Linears folded (`SPAdaINDecoder.forward`): the same
                function, fewer multiply-adds (training's setting).

        Returns:
            FloatTensor of shape (B, T, N2, 3) (or (B, T, S, 3)), metres, in the target's
            vertex order (the index's order).
        """
        C = self.config.channels
        if target.dim() != 3 or target.shape[-1] != 3:
            raise InputError(f"target must have shape (B, N2, 3), got {shape_str(target)}")
        if prepared is None:
            prepared = self.prepare_target(target, queries=False, index=index)  # (B, S, ...) with an index
        B, N2 = prepared.xyz.shape[:2]
        if z.dim() != 4 or z.shape[0] != B or z.shape[2] != N2 or z.shape[3] != C:
            raise InputError(f"z must have shape (B, T, N2, C) = ({B}, T, {N2}, {C}), "
                             f"got {shape_str(z)}")
        return self.decoder(z, prepared.xyz, prepared.weights, prepared.modulations, fold=fold)

    def forward(self, driving: torch.Tensor, target: torch.Tensor,
                frame_offset: int = 0) -> torch.Tensor:
        """Transfer the driving motion onto the target.

        Args:
            driving: FloatTensor of shape (B, T, N1, 3), the driving sequence in metres,
                any vertex order; 1 <= T and frame_offset + T <= config.max_frames.
            target: FloatTensor of shape (B, N2, 3), the target mesh in metres, any pose.
            frame_offset: temporal-embedding index of the first frame (sliding windows).

        Returns:
            FloatTensor of shape (B, T, N2, 3): the target in each driving pose, metres,
            in the target's vertex order.
        """
        self.check_inputs(driving, target, frame_offset)
        prepared = self.prepare_target(target)  # once for encoding and decoding
        return self.decode(self.latents(self.encode_frames(driving), prepared, frame_offset), target, prepared=prepared)

    def correspondence(self, driving_frame: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """(B, N2, N1) attention over every driving vertex of one frame, SMALL meshes (`correspondence.correspondence`)."""
        return correspondence.correspondence(self, driving_frame, target)

    def key_correspondence(self, driving_frame: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """((B, N2, K) attention, (B, K) key vertices) that `forward` computes (`correspondence.key_correspondence`)."""
        return correspondence.key_correspondence(self, driving_frame, target)
