"""Transfer through the target at rest: the model first unposes a posed target, then drives that.

The model's answer onto a target at rest errs about half as much as onto a target in a pose
of its own (lart_small's release evaluation: 5.02 against 10.61 x 1e-4 on the seen split):
onto a posed target it must undo the target's pose as well as apply the driving one. So the
model is first asked for the target at rest: the driving "sequence" is the domain's template
body at rest (any body at rest will do; the model transfers pose, not identity), and its
answer, refined as rigidly as possible onto the target's own patches
(`lart_mini.pipeline.rigid`: the raw answer's crumpled skin is a target the model never saw
in training), stands in for the target. The driving sequence is then transferred onto both,
the target as it is and its estimate at rest, and the two answers are blended: the estimate
at rest gets a share of up to `SHARE`. Both answers are in the target's vertex order, so the
blend is per vertex.

A target that is already at rest gains nothing from this (its estimate at rest is itself,
slightly off), and on the seen split it loses a little. So the share rises with how far the
model moved the target to bring it to rest, relative to the target's size (`distance`): 0
below `RAMP[0]`, `SHARE` above `RAMP[1]`, linear between. On 128 seen samples (seed 1, not
the release's) the self-corrected model moved the targets at rest by at most 0.0008 of their
size (mean squared distance over mean squared radius; 0.0012 at 6,890 vertices), the posed
ones by 0.0027 to 0.28, 0.09 on average.

It needs the target's faces (for the refinement). Chosen on the human's seen split, on
samples that are not the release evaluation's (benchmarks/via_rest.md): a share of 0.8, with
the target brought to rest by the self-corrected model (one round, alpha 0.4), is within 0.3%
of the best of the grid at 1,200 and at 6,890 target vertices (0.9 and 0.7 were the best
there). Every answer rigidly refined, the plain model's then goes 5.87 -> 4.73 x 1e-4 on those
128 samples, the self-corrected one 5.67 -> 4.63; targets at rest are left as they were.

In one go the model undoes only part of a pose it sees on a target, so the target is brought
to rest `ROUNDS` times, each round from the last estimate (every round's answer refined onto
the target's own patches), by the model self-corrected at `UNPOSE_ALPHA` (all of its
self-transfer error taken off), and self-corrected answers take `ANSWER_ALPHA` off when they
are blended. Chosen by a stated rule on the same seen samples (seed 1;
benchmarks/via_rest_rounds.md), of rounds 1-4, unposer alphas 0.4-1.5, answer alphas 0-0.4 and
shares 0.8 and 1: 4 rounds, alphas 1 and 0.25, share 0.8. Every answer rigidly refined, that is
4.63 -> 4.18 x 1e-4 at 1,200 target vertices and 4.63 -> 4.33 at 6,890 against the setting
above (one round, alpha 0.4); 3 rounds give 4.21 and 4.34.

Either way the answering model mostly drives a body at rest, which lart_small (trained with
nine targets in ten posed) is not specialised for. A rest driver, lart_small fine-tuned on
targets at rest only (`REST_DRIVER`), gives both answers when it is passed (`rest_driver=`),
not self-corrected, the estimate's share rising to 1; lart_small still brings the target to
rest. Chosen by a stated rule on the same seen samples (benchmarks/rest_driver.md) over which
model answers which way, the answers' alpha and the share: 4.18 -> 3.73 at 1,200 vertices and
4.33 -> 4.01 at 6,890, every answer rigidly refined. A fine-tune that brings targets to rest
(`configs/unpose_small.json`) lost to lart_small's rounds instead (benchmarks/unposer.md).

Dimensions: B batch, T frames, N0 rest body vertices, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import torch

from lart_mini.network.losses import centre

from .self_correct import ALPHA

#: The estimate at rest's share of the answer for a clearly posed target (seen split; benchmarks/via_rest.md).
SHARE = 0.8
#: Relative distances (`distance`) between which the share rises from 0 to SHARE.
RAMP = (0.001, 0.004)
#: Times the target is brought to rest, each round from the last estimate (benchmarks/via_rest_rounds.md).
ROUNDS = 4
#: The self-correction alpha of the model that brings the target to rest (benchmarks/via_rest_rounds.md).
UNPOSE_ALPHA = 1.0
#: The self-correction alpha of the answers when they are blended via rest (`transfer(self_correct=True,
#: via_rest=True)`; without via rest, self_correct.ALPHA).
ANSWER_ALPHA = 0.25
#: The human's rest driver, lart_mini/checkpoints/<REST_DRIVER>.pt: lart_small fine-tuned on targets
#: at rest only, three times in a row (configs/rest_driver_small.json; benchmarks/rest_driver_v2.md:
#: the later two bought seen samples 7% and cost unseen ones 3%). Given one, `transfer(via_rest=True, rest_driver=...)`
#: has it give both answers, onto the target and onto its estimate at rest (the model still brings
#: the target to rest), self-corrected at REST_DRIVER_ALPHA, the estimate's share up to
#: REST_DRIVER_SHARE (benchmarks/rest_driver.md).
REST_DRIVER = "rest_driver_small"
REST_DRIVER_ALPHA = 0.0
REST_DRIVER_SHARE = 1.0


def answer_setting(self_correct: bool, via: bool, rest_driver: bool = False) -> tuple[float, float]:
    """(alpha, top): the answers' self-correction alpha (0 without `self_correct`) and the estimate
    at rest's top share, for `transfer` and `evaluate` alike.

    A rest driver's answers take `REST_DRIVER_ALPHA` and `REST_DRIVER_SHARE`; the model's own
    take `ANSWER_ALPHA` when they are blended via rest, else self_correct.ALPHA, and `SHARE`.
    """
    if rest_driver:
        return (REST_DRIVER_ALPHA if self_correct else 0.0), REST_DRIVER_SHARE
    return ((ANSWER_ALPHA if via else ALPHA) if self_correct else 0.0), SHARE


@lru_cache(maxsize=None)
def _rest_body(domain: str) -> np.ndarray:
    from data_gen.dataset import centre as centre_np
    from data_gen.domains import domain as domain_named

    dom = domain_named(domain)
    mean_shape = dom.shape(**{name: mean for name, (mean, _) in dom.distribution.items()})
    return centre_np(dom.shaped_rest(dom.template("small"), mean_shape)[0]).astype(np.float32)


def rest_body(domain: str = "human") -> torch.Tensor:
    """The domain's template at rest in its mean shape, centred: FloatTensor (N0, 3), metres."""
    return torch.from_numpy(_rest_body(domain).copy())


def distance(moved: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """How far `moved` is from `target`, relative to the target's size: (B,), dimensionless.

    The mean squared vertex distance after centring both on their bounding-box centres (PMD),
    over the target's mean squared distance from its centre.

    Args:
        moved, target: FloatTensors of shape (B, N2, 3), in one vertex order, any unit.
    """
    target = centre(target)
    return (centre(moved) - target).square().sum(-1).mean(-1) / target.square().sum(-1).mean(-1)


def share(d: torch.Tensor, top: float = SHARE, ramp: tuple[float, float] = RAMP) -> torch.Tensor:
    """The estimate at rest's share for relative distances d (B,): 0 below ramp[0], `top` above ramp[1]."""
    lo, hi = ramp
    return top * ((d - lo) / (hi - lo)).clamp(0.0, 1.0)


def at_rest(run, target: torch.Tensor, refiners, rest: torch.Tensor, frames: int,
            rounds: int = ROUNDS) -> torch.Tensor:
    """The target brought to rest by the model, refined onto its own patches, `rounds` times.

    The model undoes only part of a pose it sees on a target, so each round after the first
    brings the last estimate to rest again, from where it stands; every round's answer is
    refined onto the target's own patches (it is a deformation of the target).

    Args:
        run: (driving (B, T, N0, 3), target (B, N2, 3)) -> (B, T, N2, 3), a transfer.
        target: FloatTensor of shape (B, N2, 3), metres.
        refiners: one `RigidRefiner` of each target (its faces), B of them.
        rest: FloatTensor of shape (N0, 3), a body at rest, metres.
        frames: T of the driving sequence (the rest body, `frames` times).
        rounds: how many times the target is brought to rest (at least 1).

    Returns:
        FloatTensor of shape (B, N2, 3), metres, in the target's vertex order.
    """
    if rounds < 1:
        raise ValueError(f"rounds must be at least 1, got {rounds}")
    # one tensor for every round: a transfer that keeps each driving sequence's encodings
    # encodes the rest body once
    still = rest.to(target)[None, None].expand(target.shape[0], frames, -1, -1).contiguous()
    estimate = target
    for _ in range(rounds):
        raw = run(still, estimate).mean(dim=1)  # (B, N2, 3): the frames are the same pose
        estimate = torch.stack([refine(r[None])[0] for refine, r in zip(refiners, raw)])
    return estimate


def via_rest(run, driving: torch.Tensor, target: torch.Tensor, refiners, rest: torch.Tensor, unpose=None,
             top: float = SHARE, ramp: tuple[float, float] = RAMP, frames: int | None = None,
             rounds: int = ROUNDS, keep: dict | None = None) -> torch.Tensor:
    """`run(driving, target)` blended with `run(driving, at_rest(unpose, ...))` by `share`.

    Args:
        run: (driving (B, T, N1, 3), target (B, N2, 3)) -> (B, T, N2, 3), a transfer.
        driving: FloatTensor of shape (B, T, N1, 3), metres.
        target: FloatTensor of shape (B, N2, 3), metres.
        refiners, rest: see `at_rest`.
        unpose: the transfer that brings the target to rest (default `run`). `transfer`
            passes the model self-corrected at `UNPOSE_ALPHA` (`lart_mini.pipeline.self_correct`):
            on the seen split its estimates at rest lead to less error (benchmarks/via_rest.md,
            benchmarks/via_rest_rounds.md) for one more window per round.
        top, ramp: see `share` (top 0: `run` unchanged).
        frames: T of the unposing's driving sequence (the window `run` feeds its model; default T).
        rounds: see `at_rest`.
        keep: a dict to be given the estimates at rest ("estimate", (B, N2, 3)) and their
            `distance` from the target ("distance", (B,)), for a caller that uses them again
            (`transfer(driving_rest=...)`); nothing is kept when `top` is 0.

    Returns:
        FloatTensor of shape (B, T, N2, 3), metres, in the target's vertex order.
    """
    direct = run(driving, target)
    if top == 0:
        return direct
    estimate = at_rest(unpose or run, target, refiners, rest, frames or driving.shape[1], rounds)
    moved = distance(estimate, target)  # (B,)
    if keep is not None:
        keep.update(estimate=estimate, distance=moved)
    s = share(moved, top, ramp)  # (B,)
    if not bool((s > 0).any()):  # every target is at rest already: nothing to blend
        return direct
    return direct + s[:, None, None, None] * (run(driving, estimate) - direct)
