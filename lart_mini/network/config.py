"""One dataclass holds every size and switch of the model (STYLE habit 5).

The defaults run on a 2-core laptop CPU; ``LARTConfig.paper()`` gives the paper's widths
and ``LARTConfig.npt_baseline()`` the NPT-style ablation (max-pooled pose code only).

Glossary: C = ``channels``, the width of the per-vertex features and of the latent Z.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

OUTPUTS = ("offset", "absolute")
RECONSTRUCTIONS = ("centred", "raw")
#: Fields that shape training only, not the network (a fine-tune may change them).
LOSS_FIELDS = ("reconstruction", "edge_weight", "laplacian_weight", "deformation_weight", "metric_weight",
               "metric_vertices")
NORM_WEIGHTS = ("density", "vertex")


@dataclass
class LARTConfig:
    """Sizes, variant flags and loss weights of :class:`lart_mini.LART`.

    Each variant flag is an ablation of the paper or a choice where it is silent. The paper
    gives no cost bounds; ours keep time and memory linear in N1 and N2. Loss weights are
    relative to the reconstruction loss (weight 1).

    Sizes:
        channels: C, width of the encoder output, the pose code and the latent Z
            (1024 in NPT and LART; 256 here so a CPU trains it in minutes).
        encoder_widths: hidden widths of the per-vertex encoder, 3 -> 64 -> 128 -> C.
        decoder_widths: widths of the SPAdaIN residual blocks. ``None`` derives NPT's
            rule from C: (C + 3, (C + 3) // 2, (C + 3) // 4), i.e. 1027/513/256 at C = 1024.
        key_dim: width of the attention queries and keys (values are C wide).
        temporal_layers, temporal_heads, temporal_ff_mult: the small Transformer over
            the T per-frame pose codes (feed-forward width = ff_mult * C).
        max_frames: rows of the learned temporal embedding; frame_offset + T must not
            exceed it.
        dropout: dropout inside the temporal Transformer (0 keeps train and eval equal).

    Variant flags:
        use_attention: cross-attention correspondence (paper eq. 1-2). Off: Z is the
            expanded pose code alone, as in NPT's max-pooling model.
        use_temporal: Transformer over the frames' pose codes (our choice; the paper
            is silent). Off: each frame's code is used as is.
        temporal_embedding: add the learned temporal embedding (paper 3.1).
        output: "offset" (output = target + head(x)) or "absolute" (NPT's 2 * tanh).
        norm_weights: how the instance norms (encoder, SPAdaIN) average over a mesh:
            "density" weights each vertex by its estimated share of the surface
            (`lart_mini.network.density`), so the result depends on the surface, not on how densely
            it was meshed; "vertex" is NPT's plain vertex average (checkpoints written
            before this flag existed load with it).

    Cost bounds:
        attention_chunk: queries processed at once, so at most
            B * T * attention_chunk * min(N1, max_keys) attention weights exist at a time.
        max_keys: if N1 > max_keys the keys and values come from max_keys driving
            vertices chosen by farthest point sampling (order-invariant), so cost is
            linear in N1 and N2.

    Training loss:
        reconstruction: "centred" compares prediction and ground truth each on its own
            bounding-box centre, as PMD does (so training minimises what evaluation
            measures: the encoder's norms make the model blind to where the driving body
            stands, and the data's meshes are bbox-centred); "raw" is NPT's plain MSE.
            Fine-tuning the shipped model for 150 steps, "centred" gave 24.44 x 1e-4 on 48
            seen samples against 27.62 for "raw" (same data and steps).

    Loss weights:
        edge_weight: NPT / 3D-CoreNet use 5e-4.
        laplacian_weight: the Laplacian-coordinate loss against ground truth (our addition:
            it keeps the surface smooth where PMD does not look; `losses.laplacian_loss`).
            50 was chosen on the seen split: after 400 steps x 4 it gave PMD 68.8 x 1e-4 and
            a 23.3 degree normal error against 92.8 and 27.7 without it.
        deformation_weight: every face edge's error as a vector, over its length squared
            (`losses.edge_vector_loss`: a wrong turn counted by its angle, a twist of a limb
            about its own bone as much as a swing, where PMD barely sees the twist). 0, the
            default, leaves it out (every model shipped so far).
        metric_weight: latent metric regularisation (paper eq. 3-4); our default,
            not a number from the paper.
        metric_vertices: S, vertices sampled per step for the S x S distance matrices.
    """

    channels: int = 256
    encoder_widths: tuple[int, ...] = (64, 128)
    decoder_widths: tuple[int, ...] | None = None
    key_dim: int = 64
    temporal_layers: int = 1
    temporal_heads: int = 4
    temporal_ff_mult: int = 2
    max_frames: int = 64
    dropout: float = 0.0
    use_attention: bool = True
    use_temporal: bool = True
    temporal_embedding: bool = True
    output: str = "offset"
    norm_weights: str = "density"
    attention_chunk: int = 1024
    max_keys: int = 256
    reconstruction: str = "centred"
    edge_weight: float = 5e-4
    laplacian_weight: float = 50.0
    deformation_weight: float = 0.0
    metric_weight: float = 1e-3
    metric_vertices: int = 256

    def __post_init__(self) -> None:
        # Accept lists (from JSON or a command line) but store tuples: hashable, immutable.
        self.encoder_widths = tuple(int(w) for w in self.encoder_widths)
        if self.decoder_widths is not None:
            self.decoder_widths = tuple(int(w) for w in self.decoder_widths)
        positive = ["channels", "key_dim", "max_frames", "attention_chunk", "max_keys",
                    "temporal_heads", "temporal_ff_mult", "metric_vertices"]
        for name in positive:
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.temporal_layers < 0:
            raise ValueError(f"temporal_layers must be >= 0, got {self.temporal_layers}")
        if any(w < 1 for w in self.encoder_widths + (self.decoder_widths or ())):
            raise ValueError("encoder_widths and decoder_widths must be positive")
        if self.decoder_widths == ():
            raise ValueError("decoder_widths must hold at least one width (or be None)")
        if self.output not in OUTPUTS:
            raise ValueError(f"output must be one of {OUTPUTS}, got {self.output!r}")
        if self.reconstruction not in RECONSTRUCTIONS:
            raise ValueError(f"reconstruction must be one of {RECONSTRUCTIONS}, got {self.reconstruction!r}")
        if self.norm_weights not in NORM_WEIGHTS:
            raise ValueError(f"norm_weights must be one of {NORM_WEIGHTS}, got {self.norm_weights!r}")
        if self.use_temporal and self.channels % self.temporal_heads:
            raise ValueError(f"channels ({self.channels}) must be divisible by "
                             f"temporal_heads ({self.temporal_heads})")

    @property
    def decoder_channels(self) -> tuple[int, ...]:
        """Widths of the decoder blocks; NPT's C+3, (C+3)//2, (C+3)//4 unless given."""
        if self.decoder_widths is not None:
            return self.decoder_widths
        c = self.channels + 3
        return (c, c // 2, c // 4)

    @classmethod
    def paper(cls, **overrides: Any) -> LARTConfig:
        """The paper's sizes: C = 1024, decoder 1027 / 513 / 256 (NPT).

        The key width is not given in the paper; we keep ``key_dim`` = 64.
        """
        return dataclasses.replace(cls(channels=1024), **overrides)

    @classmethod
    def npt_baseline(cls, **overrides: Any) -> LARTConfig:
        """NPT-style ablation: same encoder and SPAdaIN decoder, max-pooled pose code only.

        No attention, no temporal Transformer or embedding, no metric loss: every frame
        is transferred on its own. The output head stays the default ("offset") so the
        ablation changes one thing; pass ``output="absolute"`` for NPT's 2 * tanh head.
        """
        base = cls(use_attention=False, use_temporal=False, temporal_embedding=False,
                   metric_weight=0.0)
        return dataclasses.replace(base, **overrides)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (tuples become lists) for checkpoints."""
        out = dataclasses.asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LARTConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise ValueError."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown LARTConfig keys: {unknown}")
        return cls(**data)
