"""Turns from the driving body: the answer re-made of the target's own patches, turned as the driving body's turn.

The model's limbs come out turned the wrong way about their bones: with the package's best
setting the human's arm segments are 17-21 degrees from the truth (most of it a twist about
the bone), where the face normals err most (benchmarks/where_errors.md). Yet the driving
frames hold each piece's turn exactly, if the driving body's rest mesh is known: a piece of
the driving body is turned from rest to frame t by the rotation that best maps its rest
vertices onto its frame-t vertices (Kabsch), and two bodies in the same pose have their
pieces turned alike, whatever their proportions (the same joint angles turn the same bones).
`lart-mini transfer --motion NAME` makes its driving body, so it knows that rest mesh; for
frames of your own it is an input (`--driving-rest`), and without it nothing here runs
(estimated by the model, the driving body's rest is too far off: it gave no gain, below).
It needs the two bodies to share a rest pose: the domain's (data_gen's; the human's stands with
its arms 45 degrees down), which `via_rest` also brings a posed target to.

So, given the driving rest D0 (N1, 3) and frames D_t:
1. the target at rest Q0 is the target itself if it is at rest, else `via_rest`'s estimate of
   it (the model's, refined onto the target's own patches);
2. each target vertex's counterpart on the driving body is its nearest driving vertex at rest,
   both rests centred and scaled to a unit bounding box per axis (the same rest pose, so the
   same limb is nearest: it needs no learned correspondence);
3. each piece of Q0 (`twist.Pieces`: around the rigid refinement's patch anchors, about
   13 cm along the surface) takes the turn R_t of its counterparts' points from D0 onto D_t;
4. every frame is the as-rigid-as-possible surface made of Q0's patches turned by those R_t
   and pulled towards the pipeline's answer (`RigidRefiner.placed`, the refinement's energy
   and weight): the answer says where each piece goes, the driving body how it is turned.

For a posed target, Q0 carries the model's error in unposing it, and the turns may be taken as
a share `POSED_SHARE` of the way from the answer's own turns (of Q0's pieces) to the driving
body's (a turn scaled along its shortest arc). Chosen by a rule fixed before its run on the
human's seen split (samples of seed 1, not the release evaluation's; benchmarks/driving_turns.md):
of shares 0, 0.5 and 1, the lowest face-normal error among those not worse in PMD, on top of the
package's best setting: share 1, PMD 2.620 -> 1.930 x 1e-4 at 1,200 target vertices (64 samples,
better on 59) and 2.973 -> 2.189 at 6,890 (16, better on 15), face normals 7.46 -> 4.88 and
10.05 -> 6.84 degrees. Targets at rest gain most (normals 6.9 -> 2.8 at 1,200 vertices), posed
ones less (7.8 -> 6.2: their estimate at rest is the model's). With the driving body's rest
estimated by the model instead (its first frame brought to rest as a target is), PMD 2.691 and
normals 8.12: no gain, which is why the rest mesh is an input and never guessed.
On the release evaluation's samples, paired with the best setting: seen 2.98 -> 2.20, unseen
4.64 -> 3.04 (better on 127 of 128), face normals 7.67 -> 5.00 on seen and 9.04 -> 5.68 degrees
at 6,890 target vertices. It costs 0.3 s once and 3 ms a frame at 6,890 target vertices.

`transfer` applies it last (before `twist`), to the pipeline's whole answer; `lart-mini transfer
--driving-turns` and `evaluate --driving-turns` turn `--via-rest` on with it, since a posed
target must be turned from its estimate at rest.

Dimensions: T frames, N1 driving vertices, N2 target vertices, M pieces (one per patch).
"""
from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from lart_mini.meshes.validate import InputError, check_faces
from .rigid import ANCHORS, WEIGHT, RigidRefiner
from .twist import RADIUS, Pieces
from .via_rest import RAMP

#: The share of the way from the answer's own turns to the driving body's, for a posed target
#: (one at rest takes them whole; benchmarks/driving_turns.md).
POSED_SHARE = 1.0


def unit_box(vertices: np.ndarray) -> np.ndarray:
    """(N, 3): `vertices` (N, 3) centred on their bounding box and scaled to extent 1 on each axis."""
    low, high = vertices.min(0), vertices.max(0)
    return (vertices - (low + high) / 2) / np.maximum(high - low, 1e-12)


def partway(start: np.ndarray, end: np.ndarray, share: float) -> np.ndarray:
    """(..., 3, 3): rotations a `share` of the way from `start` to `end` (..., 3, 3), along the shortest arc."""
    if share == 1:
        return end
    step = Rotation.from_matrix((np.swapaxes(start, -1, -2) @ end).reshape(-1, 3, 3)).as_rotvec() * share
    return start @ Rotation.from_rotvec(step).as_matrix().reshape(start.shape)


class DrivingTurns:
    """Everything that depends on the two bodies at rest, and the re-made answer.

    Args:
        target_rest: array or tensor of shape (N2, 3), metres: the target at rest (Q0).
        faces: int array or tensor of shape (F2, 3), the target's triangles.
        driving_rest: array or tensor of shape (N1, 3), metres: the driving body at rest (D0),
            in the driving frames' vertex order.
        share: see `POSED_SHARE` (1: the driving body's turns whole).
        weight, radius, anchors: the refinement's pull (`rigid.WEIGHT`), the pieces' reach
            (`twist.RADIUS`) and their number (`rigid.ANCHORS`).
        refiner: a `RigidRefiner` already built on `target_rest` and `faces` with `weight` and
            `anchors` (the caller's, for a target at rest): used instead of building it again,
            its factorisation being most of this class's set-up.
    """

    def __init__(self, target_rest, faces, driving_rest, share: float = 1.0, weight: float = WEIGHT,
                 radius: float = RADIUS, anchors: int = ANCHORS, refiner: RigidRefiner | None = None) -> None:
        q = np.asarray(torch.as_tensor(target_rest).detach().cpu(), dtype=np.float64)
        d = np.asarray(torch.as_tensor(driving_rest).detach().cpu(), dtype=np.float64)
        f = check_faces(faces, len(q), "target faces")
        if d.ndim != 2 or d.shape[1] != 3 or len(d) < 3 or not np.isfinite(d).all():
            raise InputError(f"the driving body at rest must be finite points of shape (N1, 3), N1 >= 3, "
                             f"got shape {d.shape}")
        if not 0 <= share <= 1:
            raise InputError(f"the share of the driving body's turns must be in [0, 1], got {share}")
        self.share, self._d = share, d
        self.pieces = Pieces(q, f, radius, anchors)
        self.refiner = refiner or RigidRefiner(q, f, weight=weight, anchors=anchors)
        self.counterpart = cKDTree(unit_box(d)).query(unit_box(q))[1]  # (N2,): a driving vertex each
        self._source = d[self.counterpart]  # (N2, 3): the counterparts at rest

    def __call__(self, answer: torch.Tensor, driving: torch.Tensor) -> torch.Tensor:
        """The answer re-made: (T, N2, 3), the answer's dtype and device.

        Args:
            answer: FloatTensor of shape (T, N2, 3), metres, in the target's vertex order.
            driving: FloatTensor of shape (T, N1, 3), metres: the driving frames themselves (not
                the driving-corrected ones), in `driving_rest`'s vertex order.
        """
        n1, n2 = len(self._d), len(self._source)
        if driving.dim() != 3 or driving.shape[1:] != (n1, 3) or answer.dim() != 3 \
                or answer.shape[1:] != (n2, 3) or len(answer) != len(driving):
            raise InputError(f"driving turns need driving frames (T, {n1}, 3) and an answer (T, {n2}, 3), "
                             f"got {tuple(driving.shape)} and {tuple(answer.shape)}")
        frames = driving.detach().cpu().double().numpy()[:, self.counterpart]  # (T, N2, 3)
        turns = np.stack([self.pieces.rotations(self._source, frame) for frame in frames])  # (T, M, 3, 3)
        if self.share < 1:
            own = np.stack([self.pieces.rotations(self.pieces.rest, a) for a in answer.detach().cpu().double().numpy()])
            turns = partway(own, turns, self.share)
        return self.refiner.placed(answer, turns)


def remade(answer: torch.Tensor, driving: torch.Tensor, target: torch.Tensor, driving_rest: torch.Tensor,
           faces, kept: dict, index: int, refiner: RigidRefiner | None = None) -> torch.Tensor:
    """One batch element's answer (T, N2, 3) re-made by the driving body's turns (`DrivingTurns`).

    The target at rest is `kept`'s estimate (`via_rest.via_rest(keep=...)`'s) where the target
    was moved by more than `via_rest.RAMP[0]` to bring it to rest, else the target itself; all
    in metres, centred. driving: (T, N1, 3), the frames as given; driving_rest: (N1, 3);
    refiner: the caller's `RigidRefiner` of `target` (default settings), if it has one, reused
    when the target is its own rest.
    """
    posed = "distance" in kept and bool(kept["distance"][index] > RAMP[0])
    own = kept["estimate"][index] if posed else target
    return DrivingTurns(own, faces, driving_rest, share=POSED_SHARE if posed else 1.0,
                        refiner=None if posed else refiner)(answer, driving)
