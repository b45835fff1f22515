"""Self-correction: the model's error on a target driven by itself, partly taken off every transfer onto it.

Asked to transfer a target's own pose onto that target, a perfect model returns the target
unchanged. The trained one does not: on 32 of lart_small_v12's seen samples this self-transfer
is off by 3.5 x 1e-4 (PMD), against 8.1 for the real transfers, and part of that error
recurs in every transfer onto the same body (taking it off helps, below). So `self_correct` runs the model once more, with the target as the driving
sequence, takes the error e (per vertex, in the target's frame), and subtracts a share
`alpha` of it from the answer, each vertex's e first turned by the rotation its
neighbourhood underwent between the target and the answer (a bent arm's error bends with it).

The rotations are fitted (Kabsch: the best rotation between two point sets, by SVD) at
`ANCHORS` vertices spread over the target by farthest point sampling, each from its
`NEIGHBOURS` nearest anchors, and every vertex takes its nearest anchor's rotation: the
same neighbourhoods on a target of 1,200 or 100,000 vertices, however it is meshed, and no
dependence on vertex order. The cost is one more window of the model per target, whatever
the sequence's length.

Chosen on the human's seen split only, with lart_small_v12, the checkpoint shipped then:
alpha = 0.4 of 0.25-1.0 (PMD 7.87 x 1e-4 against 7.90 at 0.5 and 9.74 at 1: only part of
the self-transfer's error is the body's, and taking all of it off makes things worse), and
the rotations (8.25 without them). On the shipped lart_small's 128 seen samples
(`benchmarks/self_correct.md`, a 2-core EPYC) PMD goes 7.95 -> 7.00 at 0.4 (paired 95%
interval of the gain [+0.65, +1.24], better on 101 of 128; 0.5 is now a shade lower, 6.98)
and the face-normal error 16.0 -> 13.4 degrees; reported, not chosen on: unseen 17.49 ->
16.88, and with mirror averaging as well 6.52 seen and 15.05 unseen. The quadruped and the hand gain
little (4.19 -> 4.15 and 0.30 -> 0.28 on seen).

Dimensions: B batch, T frames, N1 driving vertices, N2 target vertices, M anchors, K neighbours.
"""
from __future__ import annotations

import torch
from torch import nn

from lart_mini.network.attention import farthest_point_indices

#: Share of the self-transfer's error subtracted (chosen on the seen split; benchmarks/self_correct.md).
ALPHA = 0.4
#: Target vertices the rotations are fitted at, and how many of them make a neighbourhood.
ANCHORS, NEIGHBOURS = 512, 32
#: Target vertices matched to their nearest anchor at a time (bounds a (B, chunk, M) distance matrix).
_OWNER_CHUNK = 8192


def self_error(run, target: torch.Tensor, frames: int) -> torch.Tensor:
    """The model's error on a target driven by itself, per vertex, its mean over vertices removed.

    Args:
        run: (driving (B, T, N1, 3), target (B, N2, 3)) -> (B, T, N2, 3), a transfer.
        target: FloatTensor of shape (B, N2, 3), metres.
        frames: T of the self-transfer's driving sequence (the target, `frames` times).

    Returns:
        FloatTensor of shape (B, N2, 3), metres: run's answer minus the target, averaged
        over the frames; its mean over vertices is removed (a shift of the whole body is
        not an error PMD sees, and subtracting one would move the answer).
    """
    still = target[:, None].expand(-1, frames, -1, -1).contiguous()  # (B, frames, N2, 3)
    e = (run(still, target) - target[:, None]).mean(dim=1)  # (B, N2, 3)
    return e - e.mean(dim=1, keepdim=True)


def kabsch(source: torch.Tensor, moved: torch.Tensor) -> torch.Tensor:
    """Best rotations R (det +1) with R @ source_k ~ moved_k, each point set about its own mean.

    Args:
        source, moved: FloatTensors of shape (..., K, 3), corresponding points.

    Returns:
        FloatTensor of shape (..., 3, 3).
    """
    a = source - source.mean(dim=-2, keepdim=True)
    b = moved - moved.mean(dim=-2, keepdim=True)
    u, _, vh = torch.linalg.svd(a.transpose(-1, -2) @ b)  # of the covariance sum_k a_k b_k^T, (..., 3, 3)
    r = vh.transpose(-1, -2) @ u.transpose(-1, -2)  # V U^T
    # A reflection (det -1) fits a flat or noisy neighbourhood as well: flip V's last axis.
    flip = torch.ones_like(r[..., 0])  # (..., 3)
    flip[..., 2] = torch.sign(torch.linalg.det(r))
    return (vh.transpose(-1, -2) * flip[..., None, :]) @ u.transpose(-1, -2)


class AnchorFrames:
    """Where a target's rotations are fitted: anchors, their neighbourhoods, each vertex's anchor.

    Args:
        target: FloatTensor of shape (B, N2, 3), metres.
        anchors, neighbours: M and K (each capped by what the target has).
    """

    def __init__(self, target: torch.Tensor, anchors: int = ANCHORS, neighbours: int = NEIGHBOURS) -> None:
        B, N2, _ = target.shape
        M = min(anchors, N2)
        self.index = farthest_point_indices(target, M)  # (B, M)
        points = torch.gather(target, 1, self.index[..., None].expand(-1, -1, 3))  # (B, M, 3)
        self.neighbours = torch.cdist(points, points).topk(min(neighbours, M), largest=False).indices  # (B, M, K)
        self.owner = torch.cat([torch.cdist(target[:, s:s + _OWNER_CHUNK], points).argmin(dim=-1)
                                for s in range(0, N2, _OWNER_CHUNK)], dim=1)  # (B, N2)
        self.rest = self._hoods(target[:, None])  # (B, 1, M, K, 3)

    def _hoods(self, x: torch.Tensor) -> torch.Tensor:
        """Each anchor's neighbourhood in x (B, T, N2, 3): (B, T, M, K, 3)."""
        B, T = x.shape[:2]
        M, K = self.neighbours.shape[1:]
        rows = torch.gather(self.index, 1, self.neighbours.flatten(1))  # (B, M * K) vertex indices
        picked = torch.gather(x, 2, rows[:, None, :, None].expand(B, T, -1, 3))  # (B, T, M * K, 3)
        return picked.view(B, T, M, K, 3)

    def rotate(self, posed: torch.Tensor, vectors: torch.Tensor) -> torch.Tensor:
        """Each vertex's vector turned by its anchor's rotation from the target to `posed`.

        Args:
            posed: FloatTensor of shape (B, T, N2, 3): the target in T poses, metres.
            vectors: FloatTensor of shape (B, N2, 3), in the target's frame.

        Returns:
            FloatTensor of shape (B, T, N2, 3).
        """
        rotations = kabsch(self.rest, self._hoods(posed))  # (B, T, M, 3, 3)
        B, T = posed.shape[:2]
        out = torch.empty_like(posed)
        for t in range(T):  # per frame: a (B, N2, 3, 3) tensor at a time, not (B, T, N2, 3, 3)
            per_vertex = torch.gather(rotations[:, t], 1, self.owner[..., None, None].expand(-1, -1, 3, 3))
            out[:, t] = (per_vertex @ vectors[..., None])[..., 0]
        return out


def self_correct(run, driving: torch.Tensor, target: torch.Tensor, alpha: float = ALPHA,
                 frames: int | None = None) -> torch.Tensor:
    """`run(driving, target)` with a share `alpha` of the model's self-transfer error taken off.

    Args:
        run: (driving (B, T, N1, 3), target (B, N2, 3)) -> (B, T, N2, 3), a transfer.
        driving: FloatTensor of shape (B, T, N1, 3), metres.
        target: FloatTensor of shape (B, N2, 3), metres.
        alpha: share of the error subtracted (0: `run` unchanged).
        frames: T of the self-transfer (the window `run` feeds its model; default T).

    Returns:
        FloatTensor of shape (B, T, N2, 3), metres, in the target's vertex order.
    """
    out = run(driving, target)
    if alpha == 0:
        return out
    e = self_error(run, target, frames or driving.shape[1])  # (B, N2, 3)
    return out - alpha * AnchorFrames(target).rotate(out, e)


class SelfCorrected(nn.Module):
    """A model whose forward is `self_correct` of the wrapped one: the same call signature
    (driving (B, T, N1, 3), target (B, N2, 3)) -> (B, T, N2, 3), twice the work of one window.

    Args:
        model: a LART (any variant), or a `MirrorAveraged` one.
        alpha: see `self_correct`.
    """

    def __init__(self, model: nn.Module, alpha: float = ALPHA) -> None:
        super().__init__()
        self.model, self.alpha = model, alpha

    def forward(self, driving: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        return self_correct(self.model, driving, target, self.alpha)
