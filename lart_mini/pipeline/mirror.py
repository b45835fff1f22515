"""Mirror averaging: transfer a motion and its left-right mirror image, and average the two.

A body that is left-right symmetric (the human, the quadruped) has a mirror image that is
a body of the same kind, and a mirrored motion is a motion of the same kind (a left kick
becomes a right kick). So the model can be asked twice: once as given, once with the
driving sequence and the target mirrored (x -> -x, data_gen's left is +X), its answer
mirrored back. The trained model is not exactly symmetric, and the two answers err
differently; their mean errs less. On the shipped lart_small's 128 seen samples (a 2-core
EPYC, benchmarks/mirror_average.md) PMD goes 7.95 -> 7.65 x 1e-4 (paired 95% interval of
the gain [+0.16, +0.44]; 8.81 -> 8.35 for lart_small_v12, where it was chosen) and the
face-normal error 16.0 -> 14.7 degrees, for twice the time of one transfer. The quadruped's
model gains nothing from it (4.19 -> 4.19).

The average is exactly mirror-equivariant, whatever the model: mirroring the inputs
mirrors the output (tests/test_mirror.py). A right hand's mirror image is a left hand,
which the hand model never saw, so its domain is refused (`check_symmetric`).

Dimensions: B batch, T frames, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

import torch
from torch import nn

from lart_mini.meshes.validate import InputError
from lart_mini.network.losses import bbox_centre

#: x -> -x: data_gen's bodies face +Z with Y up, so their left-right axis is X.
MIRROR = (-1.0, 1.0, 1.0)


def mirror(points: torch.Tensor) -> torch.Tensor:
    """The mirror image (..., N, 3) of points (..., N, 3) in the plane x = 0."""
    return points * points.new_tensor(MIRROR)


def check_symmetric(domain: str) -> None:
    """Raise InputError unless `domain`'s bodies and motions are left-right symmetric."""
    from data_gen import domain as load_domain

    if not load_domain(domain).mirror_symmetric:
        raise InputError(f"mirror averaging needs a left-right symmetric body; the {domain} domain's "
                         f"mirror image is not one of its bodies (a right hand mirrored is a left hand)")


def mirror_average(run, driving: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The mean of `run(driving, target)` and the mirrored `run` of the mirrored inputs.

    Each mesh is centred on its bounding-box centre first (the training protocol), so the
    mirror plane passes through it; the output is moved back to the target's centre.

    Args:
        run: (driving (B, T, N1, 3), target (B, N2, 3)) -> (B, T, N2, 3), a transfer.
        driving: FloatTensor of shape (B, T, N1, 3), metres.
        target: FloatTensor of shape (B, N2, 3), metres.

    Returns:
        FloatTensor of shape (B, T, N2, 3), metres, in the target's vertex order.
    """
    where = bbox_centre(target)[:, None]  # (B, 1, 1, 3)
    driving, target = driving - bbox_centre(driving), target - where[:, 0]
    plain = run(driving, target)
    mirrored = mirror(run(mirror(driving), mirror(target)))
    return (plain + mirrored) / 2 + where


class MirrorAveraged(nn.Module):
    """A model whose forward is `mirror_average` of the wrapped one: the same call signature
    (driving (B, T, N1, 3), target (B, N2, 3)) -> (B, T, N2, 3), twice the work.

    Args:
        model: a LART (any variant).
    """

    def __init__(self, model: nn.Module) -> None:
        super().__init__()
        self.model = model

    def forward(self, driving: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        return mirror_average(self.model, driving, target)
