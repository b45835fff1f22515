"""Driving correction: the model's shortfall on the driving body, driven by its own motion, added to the motion it is fed.

Asked to transfer a driving sequence onto the driving body itself (its first frame), a
perfect model gives the sequence back. The trained one falls short, and much of the
shortfall is the motion's, not the body's: a bend it under-does on one body it under-does
on the next. So the whole answer (every option the caller chose) is first computed onto
the driving body, its error e_t = D_t - A_t taken per driving vertex and frame, and the
model is then fed D_t + beta e_t: the motion exaggerated where the model is known to fall
short of it. The error lives on the driving vertices, so no correspondence between the
two bodies is needed, and the cost is one more transfer of the sequence, onto a body of
N1 vertices.

Self-correction (`lart_mini.pipeline.self_correct`) is its counterpart on the target's
side: the model's error on the target driven by the target's own pose, taken off the
answer. This one corrects the motion instead, and it is an input to the model, so the
answer is still the model's own decoding of a target it was given.

Chosen by a rule fixed before its run (benchmarks/drive_correct.py), on the human's seen
split (samples of seed 1, not the release evaluation's), with the package's best setting
(via rest with the rest driver answering, rigidly refined): beta 0.25 of 0, 0.25, 0.5 and
0.75, PMD 3.482 -> 3.359 x 1e-4 at 1,200 target vertices (128 samples) and 3.850 -> 3.698 at
6,890 (24), 0.963 of beta 0's on average (0.5: 0.965, 0.75: 1.006). Taking more than a
share of the error overshoots: the shortfall is only partly the motion's. Iterating
(feeding the corrected sequence back onto the driving body and correcting again) did not
help on a first look at 32 of those samples (beta 0.5: 3.54 -> 3.28 once, 3.29 twice, 3.36
three times).

Dimensions: B batch, T frames, N1 driving vertices.
"""
from __future__ import annotations

import torch

from lart_mini.network.losses import centre

from .rigid import RigidRefiner

#: Share of the driving body's self-transfer error added to the driving sequence (benchmarks/drive_correct.md).
BETA = 0.25


def drive_error(answer, driving: torch.Tensor, refiners=None) -> torch.Tensor:
    """The driving sequence minus the answer onto the driving body's first frame, per vertex.

    Args:
        answer: (driving (B, T, N1, 3), target (B, N1, 3), refiners) -> (B, T, N1, 3), the
            whole transfer the caller will use (options, refinement and all).
        driving: FloatTensor of shape (B, T, N1, 3), metres.
        refiners: what `answer` takes with a target: the driving bodies' (one per batch
            element, built on driving[:, 0] and the driving faces), or None.

    Returns:
        FloatTensor of shape (B, T, N1, 3), metres: each frame's error, both sides centred on
        their bounding-box centres (a shift of the whole body is not an error PMD sees).
    """
    own = answer(driving, driving[:, 0], refiners)  # (B, T, N1, 3)
    return centre(driving) - centre(own)


def drive_corrected(answer, driving: torch.Tensor, faces=None, beta: float = BETA) -> torch.Tensor:
    """The driving sequence with a share `beta` of its `drive_error` added: (B, T, N1, 3), metres,
    each frame centred on its bounding-box centre again (the model's inputs always are).

    Args:
        answer, driving: as `drive_error`.
        faces: for an answer that refines (via rest, rigid), the driving mesh's triangles, one
            (F1, 3) per batch element: each driving body's `RigidRefiner` is built on its first
            frame from them. None: `answer` is given no refiners.
        beta: the share; 0 gives `driving` unchanged (and runs nothing).
    """
    if beta == 0:
        return driving
    refiners = None if faces is None else [RigidRefiner(d, f) for d, f in zip(driving[:, 0], faces)]
    return centre(driving + beta * drive_error(answer, driving, refiners))
