"""Per-vertex encoder shared by the driving frames and the target (NPT; paper 3.1).

Glossary:
    B  batch            T  frames
    N  vertices (N1 for a driving frame, N2 for the target)
    C  channels (config.channels)

Layout is (..., N, C): an ``nn.Linear`` applied to the last axis is the papers' 1x1
Conv1d over vertices, with no transposes.
"""

from __future__ import annotations

import torch
from torch import nn

IN_EPS = 1e-5  # the eps of torch.nn.InstanceNorm1d, so results match NPT's layers


def vertex_instance_norm(x: torch.Tensor, eps: float = IN_EPS,
                         weights: torch.Tensor | None = None) -> torch.Tensor:
    """Instance normalisation over the vertex axis, no affine, instance statistics always.

    Without weights it equals ``F.instance_norm`` on the (B, C, N) transpose: for every
    sample and channel, subtract the mean over vertices and divide by sqrt(biased variance
    + eps). There are no running statistics, so train and eval behave the same (as NPT's
    InstanceNorm1d). With weights (each vertex's share of the surface, `density`), the mean
    and variance are weighted: surface integrals, so the meshing's density does not matter.

    Args:
        x: FloatTensor of shape (..., N, C).
        weights: None, or FloatTensor of shape (..., N, 1) summing to 1 over N
            (broadcastable to x's leading dims).

    Returns:
        FloatTensor of shape (..., N, C).
    """
    if weights is not None:
        mean, rstd = norm_statistics(x, weights, eps)
        return (x - mean) * rstd
    # Two passes over centred values: as stable as torch.var, but mean-of-squares along
    # the vertex axis is ~3x faster on the CPU than var's strided reduction (lart-mini bench).
    centred = x - x.mean(dim=-2, keepdim=True)  # (..., N, C)
    var = centred.square().mean(dim=-2, keepdim=True)  # (..., 1, C), biased
    # eps inside the sqrt, as torch does: a channel constant over vertices maps to 0, not NaN.
    return centred * torch.rsqrt(var + eps)


def norm_statistics(x: torch.Tensor, weights: torch.Tensor | None = None,
                    eps: float = IN_EPS) -> tuple[torch.Tensor, torch.Tensor]:
    """`vertex_instance_norm`'s mean and 1 / sqrt(variance + eps) over vertices, each (..., 1, C).

    With weights, the weighted sums over vertices are matrix products (w^T x): one read of
    x each, where a multiply then a sum would write and read an x-sized product too (and
    keep it for the backward pass).

    Args:
        x: FloatTensor of shape (..., N, C). weights: None (vertex means), or (..., N, 1)
            summing to 1 over N.
    """
    if weights is None:
        mean = x.mean(dim=-2, keepdim=True)
        return mean, torch.rsqrt((x - mean).square().mean(dim=-2, keepdim=True) + eps)
    w_row = weights.transpose(-1, -2)  # (..., 1, N)
    mean = w_row @ x  # (..., 1, C)
    var = w_row @ (x - mean).square()  # (..., 1, C)
    return mean, torch.rsqrt(var + eps)


class VertexEncoder(nn.Module):
    """Per-vertex MLP 3 -> 64 -> 128 -> C, each Linear followed by instance norm and ReLU.

    Because every vertex is processed alike and the norm pools over all vertices, the
    features are equivariant to vertex order; the norm also makes them invariant to
    translating (and uniformly scaling) the mesh.

    Args:
        channels: C, the output width.
        widths: hidden widths, (64, 128) in NPT.
    """

    def __init__(self, channels: int, widths: tuple[int, ...] = (64, 128)) -> None:
        super().__init__()
        sizes = (3, *widths, channels)
        # No bias: the instance norm right after subtracts the per-channel mean, so a bias
        # would be a dead parameter (zero gradient).
        self.layers = nn.ModuleList(
            nn.Linear(c_in, c_out, bias=False) for c_in, c_out in zip(sizes[:-1], sizes[1:])
        )

    def forward(self, xyz: torch.Tensor, weights: torch.Tensor | None = None,
                stats: list | None = None) -> torch.Tensor:
        """Encode vertices.

        Args:
            xyz: FloatTensor of shape (B, N, 3) or (B, T, N, 3), coordinates in metres.
            weights: None (plain vertex averages in the norms) or the vertices' surface
                shares, FloatTensor of shape (B, N, 1) or (B, T, N, 1) (`density`).
            stats: None, or every norm's (mean, 1 / std) over the whole mesh
                (`streaming.encoder_statistics`): xyz may then be any of the mesh's
                vertices, and weights is not read.

        Returns:
            FloatTensor of shape (B, N, C) or (B, T, N, C), non-negative features.
        """
        if stats is not None:
            x = self.linear_output(xyz, stats[:-1], len(self.layers) - 1, raw=False)
            return normalised_linear(self.layers[-1], x, *stats[-1])
        x = xyz
        for layer in self.layers:
            x = vertex_instance_norm(layer(x), weights=weights).relu_()  # (..., N, width); in place: the norm output is fresh
        return x

    def last_layer(self, xyz: torch.Tensor, weights: torch.Tensor | None = None
                   ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """The last Linear's output before its norm, and the norm's statistics.

        `forward` is ReLU((y - mean) * rstd) of these. A caller that needs the features of
        a few vertices and their max over all (`LART.encode_frames`) normalises just those:
        the norm and ReLU are non-decreasing, so the max commutes with them.

        Args: as `forward` (no stats).

        Returns:
            (y (..., N, C), (mean, rstd), each (..., 1, C)).
        """
        x = xyz
        for layer in self.layers[:-1]:
            x = vertex_instance_norm(layer(x), weights=weights).relu_()  # (..., N, width)
        y = self.layers[-1](x)  # (..., N, C)
        return y, norm_statistics(y, weights)

    def linear_output(self, xyz: torch.Tensor, stats: list, depth: int, raw: bool = True) -> torch.Tensor:
        """Layer `depth`'s Linear output (..., N, width), the norms before it taken from `stats`.

        raw=False: the input of layer `depth` instead (the previous layer's normalised ReLU).
        """
        x = xyz
        for layer, (mean, rstd) in zip(self.layers[:depth], stats):
            x = normalised_linear(layer, x, mean, rstd)  # (..., N, width)
        return self.layers[depth](x) if raw else x


def normalised_linear(layer: nn.Linear, x: torch.Tensor, mean: torch.Tensor, rstd: torch.Tensor) -> torch.Tensor:
    """ReLU((layer(x) - mean) * rstd) for a bias-free `layer`, with statistics known beforehand.

    The norm is folded into the weights, (x W^T - mean) rstd = x (W^T rstd) - mean rstd, so
    one batched matrix product with a bias replaces a product and two passes over its output.

    Args:
        layer: a bias-free Linear (in -> W). x: FloatTensor of shape (..., S, in).
        mean, rstd: FloatTensors of shape (..., 1, W), the norm's statistics (leading dims
            broadcastable to x's).

    Returns:
        FloatTensor of shape (..., S, W).
    """
    *lead, S, width_in = x.shape
    W = layer.out_features
    weight = (layer.weight.T * rstd).expand(*lead, width_in, W).reshape(-1, width_in, W)  # (M, in, W)
    shift = (-mean * rstd).expand(*lead, 1, W).reshape(-1, 1, W)  # (M, 1, W)
    return torch.baddbmm(shift, x.reshape(-1, S, width_in), weight).view(*lead, S, -1).relu_()
