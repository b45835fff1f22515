"""SPAdaIN decoder: per-vertex latent + target coordinates -> the target in each pose (NPT).

As in NPT the decoder input is the latent concatenated with the target xyz, and every
residual block is conditioned on the target xyz again through SPAdaIN. NPT's widths are
C + 3 = 1027, 513, 256, then a head to 3.

Glossary:
    B  batch    T  frames    N2 target vertices    C channels of the latent Z
"""

from __future__ import annotations

import torch
from torch import nn

from .spadain import SPAdaINResBlock


class SPAdaINDecoder(nn.Module):
    """Stack of (Linear, SPAdaINResBlock) pairs and a head to 3 coordinates.

    The first block skips instance norm, as in NPT's max-pooling model: Z holds a pose
    code that is constant over vertices, and a norm over vertices would erase it.

    Args:
        channels: C, width of the latent Z (the input is C + 3 wide).
        widths: width of each block, e.g. (C + 3, (C + 3) // 2, (C + 3) // 4).
        output: "offset" returns target + head(x); "absolute" returns NPT's 2 * tanh(head(x)).
    """

    def __init__(self, channels: int, widths: tuple[int, ...], output: str = "offset") -> None:
        super().__init__()
        if output not in ("offset", "absolute"):
            raise ValueError(f"output must be 'offset' or 'absolute', got {output!r}")
        self.output = output
        sizes = (channels + 3, *widths)
        last = len(widths) - 1
        # A Linear feeding a normalising block needs no bias (the norm removes it), and a
        # block feeding a normalising block needs no output bias: see SPAdaINResBlock.
        self.projections = nn.ModuleList(
            nn.Linear(c_in, c_out, bias=(i == 0))
            for i, (c_in, c_out) in enumerate(zip(sizes[:-1], sizes[1:]))
        )
        self.blocks = nn.ModuleList(
            SPAdaINResBlock(width, normalize=(i > 0), out_bias=(i == last))
            for i, width in enumerate(widths)
        )
        self.head = nn.Linear(widths[-1], 3)
        if output == "offset":
            # Start near the no-motion answer (the target as it is), not at random offsets of
            # tens of centimetres; small rather than zero so gradients reach every layer.
            with torch.no_grad():
                self.head.weight.mul_(0.01)
                self.head.bias.zero_()

    def afters(self) -> list:
        """The Linear after each block: the next block's projection, then the head (`SPAdaINResBlock.folded`)."""
        return [*self.projections[1:], self.head]

    def modulations(self, target: torch.Tensor) -> list:
        """Every block's SPAdaIN modulations for a target (B, N2, 3): what decoding it many times can reuse."""
        xyz = target[:, None]  # (B, 1, N2, 3)
        return [block.modulations(xyz) for block in self.blocks]

    def forward(self, z: torch.Tensor, target: torch.Tensor, weights: torch.Tensor | None = None,
                modulations: list | None = None, fold: bool = False) -> torch.Tensor:
        """Decode every frame's latent onto the target.

        Args:
            z: FloatTensor of shape (B, T, N2, C), per-vertex, per-frame latent.
            target: FloatTensor of shape (B, N2, 3), target coordinates in metres.
            weights: None (vertex averages in the norms), or the target vertices' surface
                shares, FloatTensor of shape (B, N2, 1) (`density.surface_weights`).
            modulations: `modulations(target)` computed beforehand, or None.
            fold: fold each Linear after a block into the block's output Linears
                (`SPAdaINResBlock.folded`): the same function in fewer multiply-adds, which
                training uses; the default is the layers as NPT writes them, one by one.

        Returns:
            FloatTensor of shape (B, T, N2, 3), metres, in the target's vertex order.
        """
        xyz = target[:, None]  # (B, 1, N2, 3), broadcast over frames
        w = None if weights is None else weights[:, None]  # (B, 1, N2, 1)
        x = self.inputs(z, xyz)  # (B, T, N2, C + 3)
        per_block = modulations if modulations is not None else [None] * len(self.blocks)
        if fold:
            x = self.projections[0](x)  # (B, T, N2, width of block 0)
            for block, after, mods in zip(self.blocks, self.afters(), per_block):
                x = block.folded(x, after, xyz, w, mods)  # (B, T, N2, the next width, 3 at the end)
            return self.coordinates(x, xyz)
        for projection, block, mods in zip(self.projections, self.blocks, per_block):
            x = block(projection(x), xyz, w, mods)  # (B, T, N2, width)
        return self.finish(x, xyz)

    @staticmethod
    def inputs(z: torch.Tensor, xyz: torch.Tensor) -> torch.Tensor:
        """The first layer's input, NPT's [Z, xyz]: (B, T, N2, C + 3) from z (B, T, N2, C) and xyz (B, 1, N2, 3)."""
        B, T, N2, _ = z.shape
        return torch.cat([z, xyz.expand(B, T, N2, 3)], dim=-1)  # (B, T, N2, C + 3)

    def finish(self, x: torch.Tensor, xyz: torch.Tensor) -> torch.Tensor:
        """The head: the last block's output x (B, T, N2, width) -> coordinates (B, T, N2, 3), metres."""
        return self.coordinates(self.head(x), xyz)

    def coordinates(self, out: torch.Tensor, xyz: torch.Tensor) -> torch.Tensor:
        """The head's output (B, T, N2, 3) -> coordinates (B, T, N2, 3), metres."""
        if self.output == "offset":
            return xyz + out
        return 2 * torch.tanh(out)  # NPT: coordinates within (-2, 2) m
