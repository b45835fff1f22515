"""Spatially adaptive instance normalisation, SPAdaIN (NPT), and its residual block.

The target's raw coordinates modulate every normalised feature map, vertex by vertex:
the decoder keeps being told *whose* surface it is shaping (NPT, CVPR 2020, sec. 3.2).

Glossary:
    B  batch    T  frames    N2 target vertices    C channels of the block
"""

from __future__ import annotations

import torch
from torch import nn

from .encoder import vertex_instance_norm


class SPAdaIN(nn.Module):
    """out = IN(x) * (1 + gamma(xyz)) + beta(xyz), gamma and beta per-vertex Linear(3, C).

    NPT writes ``IN(x) * gamma(xyz) + beta(xyz)``. We use the (1 + gamma)
    re-parameterisation with gamma and beta zero-initialised (as x-transformers and
    3D-CoreNet do), so every SPAdaIN starts as a plain instance norm; the family of
    functions is the same (gamma's bias absorbs the 1).

    ``normalize=False`` drops the instance norm: NPT's max-pooling model does this in
    its first decoder block (``SPAdaIN1``), because instance norm over vertices would erase
    a pose code that is the same at every vertex.

    Args:
        channels: C, width of x.
        normalize: apply the instance norm over vertices first.
    """

    def __init__(self, channels: int, normalize: bool = True) -> None:
        super().__init__()
        self.normalize = normalize
        self.gamma = nn.Linear(3, channels)
        self.beta = nn.Linear(3, channels)
        for layer in (self.gamma, self.beta):
            nn.init.zeros_(layer.weight)
            nn.init.zeros_(layer.bias)

    def modulation(self, xyz: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(1 + gamma(xyz), beta(xyz)), each (B, 1, N2, C): a function of the target alone."""
        return 1 + self.gamma(xyz), self.beta(xyz)

    def forward(self, x: torch.Tensor, xyz: torch.Tensor, weights: torch.Tensor | None = None,
                modulation: tuple[torch.Tensor, torch.Tensor] | None = None,
                stats: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
        """Modulate x by the target coordinates.

        Args:
            x: FloatTensor of shape (B, T, N2, C) (any leading dims).
            xyz: FloatTensor of shape (B, 1, N2, 3), target coordinates in metres,
                broadcast over the frames.
            weights: None, or the target vertices' surface shares (B, 1, N2, 1) for the norm.
            modulation: `modulation(xyz)` computed beforehand (a target decoded many times), or None.
            stats: the norm's (mean, 1 / std), each (B, T, 1, C), worked out over the whole
                mesh beforehand, or None to take them from x: x may then be a chunk of the
                mesh's vertices (`streaming`), with xyz, weights and modulation the same chunk's.

        Returns:
            FloatTensor of shape (B, T, N2, C).
        """
        if self.normalize:
            if stats is None:
                x = vertex_instance_norm(x, weights=weights)  # (B, T, N2, C)
            else:
                x = (x - stats[0]) * stats[1]  # (B, T, N2, C)
        scale, shift = modulation if modulation is not None else self.modulation(xyz)
        # addcmul: one pass over x instead of a multiply and an add (x is the large tensor)
        return torch.addcmul(shift, x, scale)  # (B, T, N2, C)


class SPAdaINResBlock(nn.Module):
    """NPT's residual block: main = SPAdaIN-ReLU-Linear-SPAdaIN-ReLU-Linear,
    shortcut = SPAdaIN-ReLU-Linear, out = main + shortcut. Width C in and out.

    Args:
        channels: C.
        normalize: use instance norm in the block's SPAdaINs (False for NPT's first block).
        out_bias: give the two output Linears a bias. The decoder turns it off when the
            next block normalises, since instance norm removes a per-channel constant and
            such a bias would never receive a gradient.
    """

    def __init__(self, channels: int, normalize: bool = True, out_bias: bool = True) -> None:
        super().__init__()
        self.norm1 = SPAdaIN(channels, normalize)
        # conv1 feeds norm2 directly: its bias is dead if norm2 normalises.
        self.conv1 = nn.Linear(channels, channels, bias=not normalize)
        self.norm2 = SPAdaIN(channels, normalize)
        self.conv2 = nn.Linear(channels, channels, bias=out_bias)
        self.norm_res = SPAdaIN(channels, normalize)
        self.conv_res = nn.Linear(channels, channels, bias=out_bias)

    def modulations(self, xyz: torch.Tensor) -> tuple:
        """The three SPAdaINs' `modulation(xyz)`, in the order `forward` uses them."""
        return tuple(norm.modulation(xyz) for norm in (self.norm1, self.norm2, self.norm_res))

    def forward(self, x: torch.Tensor, xyz: torch.Tensor, weights: torch.Tensor | None = None,
                modulations: tuple | None = None) -> torch.Tensor:
        """Apply the block.

        Args:
            x: FloatTensor of shape (B, T, N2, C).
            xyz: FloatTensor of shape (B, 1, N2, 3), target coordinates in metres.
            weights: None, or the target vertices' surface shares (B, 1, N2, 1).
            modulations: `modulations(xyz)` computed beforehand, or None.

        Returns:
            FloatTensor of shape (B, T, N2, C).
        """
        m1, m2, m_res = modulations if modulations is not None else (None, None, None)
        return self.second_half(x, self.first_half(x, xyz, weights, m1), xyz, weights, (m2, m_res))

    def first_half(self, x: torch.Tensor, xyz: torch.Tensor, weights: torch.Tensor | None = None,
                   modulation: tuple | None = None, stats: tuple | None = None) -> torch.Tensor:
        """The main branch up to its second norm, conv1(ReLU(SPAdaIN(x))): (B, T, N2, C).

        Split from `second_half` because norm2 needs statistics over the whole mesh of
        what this returns (`streaming` decodes vertex chunks between the two). Arguments as
        `forward`; `stats`: x's norm statistics (see `SPAdaIN.forward`).
        """
        return self.conv1(self.norm1(x, xyz, weights, modulation, stats).relu_())  # (B, T, N2, C)

    def second_half(self, x: torch.Tensor, main: torch.Tensor, xyz: torch.Tensor,
                    weights: torch.Tensor | None = None, modulations: tuple = (None, None),
                    stats: tuple = (None, None)) -> torch.Tensor:
        """The block's output from its input x and `first_half(x)`: (B, T, N2, C).

        Args:
            modulations: (norm2's, norm_res's) `modulation(xyz)`, or Nones.
            stats: (main's, x's) norm statistics, or Nones (see `SPAdaIN.forward`).
        """
        m2, m_res = modulations
        main = self.conv2(self.norm2(main, xyz, weights, m2, stats[0]).relu_())  # (B, T, N2, C)
        shortcut = self.conv_res(self.norm_res(x, xyz, weights, m_res, stats[1]).relu_())  # (B, T, N2, C)
        return main.add_(shortcut)  # in place: a Linear's output is not needed by its backward

    def fused_output(self, after: nn.Linear) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The Linear `after` (the next projection, or the head) folded into the two output Linears.

        The block's output is conv2(a) + conv_res(b) and goes straight into `after`, all
        linear: after(conv2(a) + conv_res(b)) = [A W2, A W_res] [a; b] + A (b2 + b_res) + b_A.
        Two products C -> out (`fused_second_half`) then replace three (C -> C twice, then C -> out).

        Returns:
            (weight (out, 2 C), bias (out,) or None), for `fused_second_half`.
        """
        weight = torch.cat([after.weight @ self.conv2.weight, after.weight @ self.conv_res.weight], dim=1)
        biases = [b for b in (self.conv2.bias, self.conv_res.bias) if b is not None]
        bias = after.weight @ sum(biases) if biases else None
        if after.bias is not None:
            bias = after.bias if bias is None else bias + after.bias
        return weight, bias

    def folded(self, x: torch.Tensor, after: nn.Linear, xyz: torch.Tensor, weights: torch.Tensor | None = None,
               modulations: tuple | None = None) -> torch.Tensor:
        """after(forward(x, ...)), with `after` folded into the output Linears (`fused_output`).

        The same function as applying the two in turn, for fewer multiply-adds (training
        decodes this way: `SPAdaINDecoder.forward(fold=True)`); gradients reach every weight
        of the block and of `after` through the folded products. Arguments as `forward`.

        Returns:
            FloatTensor of shape (B, T, N2, after.out_features).
        """
        m1, m2, m_res = modulations if modulations is not None else (None, None, None)
        main = self.first_half(x, xyz, weights, m1)
        return self.fused_second_half(x, main, xyz, (m2, m_res), self.fused_output(after), weights)

    def fused_second_half(self, x: torch.Tensor, main: torch.Tensor, xyz: torch.Tensor, modulations: tuple,
                          fused: tuple, weights: torch.Tensor | None = None,
                          stats: tuple = (None, None)) -> torch.Tensor:
        """after(second_half(x, main, ...)), `after` folded in by `fused_output`.

        Args:
            x, main: FloatTensor of shape (B, T, S, C), the block's input and `first_half(x)`.
            xyz: (B, 1, S, 3). modulations, weights, stats: as `second_half` (`streaming`
                gives stats for chunks of the mesh; `folded` gives weights for the whole).
            fused: `fused_output(after)`.

        Returns:
            FloatTensor of shape (B, T, S, out).
        """
        m2, m_res = modulations
        C = x.shape[-1]
        a = self.norm2(main, xyz, weights, m2, stats[0]).relu_()  # (B, T, S, C)
        b = self.norm_res(x, xyz, weights, m_res, stats[1]).relu_()  # (B, T, S, C)
        weight, bias = fused  # (out, 2 C): two products added, the same cost as one on [a; b]
        return nn.functional.linear(b, weight[:, C:], bias).add_(nn.functional.linear(a, weight[:, :C]))
