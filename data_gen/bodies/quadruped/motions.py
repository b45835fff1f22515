"""The quadruped's degrees of freedom and gaits: walk, trot, gallop, sit, head turn, tail wag.

Each DOF is a rotation about a fixed axis of a joint's rest frame within an anatomical range
(radians) that every family respects (tests/test_quadruped.py); right-side axes mirror the
left's (`data_gen.dofs`). Every family is a smooth function of time with random amplitude,
speed, phase and side (`sample_motion`); the split into seen and unseen families is fixed.

Dimensions: T frames, J = 25 joints.
"""
from __future__ import annotations

import numpy as np

from ... import motions as generic
from ...dofs import compose_rotations, mirrored_dofs
from ...motions import raised_cosine
from ...pose import posing
from .shape import shaped_rest
from .template import JOINT_INDEX, JOINT_NAMES, MEAN_WITHERS, PARENTS

_X, _Y, _Z, _NX, _NY, _NZ = (1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)
# (joint, dof) -> (axis for the LEFT side / the midline, (low, high) radians); a positive angle
# is what the name says on either side (right axes mirrored). About +X, a positive angle swings
# a downward bone back (-Z) and tips a forward bone down. A joint's last DOF (its main swing
# or flexion) acts last, on the already abducted or turned bone.
_MID_DOFS = {
    ("pelvis", "yaw"): (_Y, (-0.3, 0.3)), ("pelvis", "roll"): (_NZ, (-0.2, 0.2)),  # roll: top to the left
    ("pelvis", "pitch"): (_NX, (-0.3, 0.8)),                 # nose up: the rump goes down
    ("spine", "side"): (_Y, (-0.3, 0.3)), ("spine", "flex"): (_X, (-0.25, 0.35)),  # flex: back rounds
    ("chest", "side"): (_Y, (-0.3, 0.3)), ("chest", "flex"): (_X, (-0.25, 0.35)),
    ("neck1", "turn"): (_Y, (-0.6, 0.6)), ("neck1", "flex"): (_X, (-0.6, 0.9)),   # flex: head lowers
    ("neck2", "turn"): (_Y, (-0.6, 0.6)), ("neck2", "flex"): (_X, (-0.5, 0.7)),
    ("head", "tilt"): (_NZ, (-0.4, 0.4)), ("head", "turn"): (_Y, (-0.6, 0.6)), ("head", "flex"): (_X, (-0.5, 0.6)),
    **{(f"tail{i}", "wag"): (_NY, (-0.7, 0.7)) for i in (1, 2, 3)},              # wag: tip to the left
    **{(f"tail{i}", "lift"): (_X, (-0.4, 0.9)) for i in (1, 2, 3)},
}
_LEFT_DOFS = {
    ("shoulder", "abduct"): (_Z, (-0.2, 0.4)), ("shoulder", "swing"): (_NX, (-0.8, 0.9)),  # swing: paw forward
    ("elbow", "flex"): (_NX, (-0.1, 1.4)),        # the forearm swings forwards and up
    ("wrist", "flex"): (_X, (-0.2, 1.8)),         # the carpus folds the paw back
    ("front_paw", "flex"): (_X, (-0.5, 0.8)),     # toes down
    ("hip", "abduct"): (_Z, (-0.2, 0.4)), ("hip", "swing"): (_NX, (-0.7, 1.3)),
    ("knee", "flex"): (_X, (-0.1, 2.1)),          # the stifle folds the shin back
    ("hock", "flex"): (_NX, (-0.2, 1.9)),         # the hock folds the cannon forward
    ("hind_paw", "flex"): (_X, (-0.5, 0.8)),
}
#: "joint.dof" -> (unit axis in the joint's rest frame, (low, high) radians).
DOFS: dict[str, tuple[np.ndarray, tuple[float, float]]] = mirrored_dofs(_MID_DOFS, _LEFT_DOFS)


def dofs_to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
    """Joint rotations (T, J, 3, 3) from {"joint.dof": (T,) radians}, composed in `DOFS` order."""
    return compose_rotations(dofs, num_frames, DOFS, JOINT_INDEX, len(JOINT_NAMES))


# ---- the families ---------------------------------------------------------------------
# Each takes times (T,) s and returns ({dof: (T,) radians}, root translation (T, 3) m).
# Animals move on the spot (a treadmill), like the humanoid's walk.

def _leg(d, prefix, leg, w, swing, lift):
    """One leg's step at phase w (T,): swings forward while cos w > 0 and folds meanwhile."""
    fold = lift * (0.5 + 0.5 * np.cos(w)) ** 2  # smooth, peaks at mid-swing, 0 at mid-stance
    if leg == "front":
        d.update({prefix + "shoulder.swing": swing * np.sin(w), prefix + "elbow.flex": 0.6 * fold,
                  prefix + "wrist.flex": 1.1 * fold, prefix + "front_paw.flex": 0.3 * fold})
    else:
        d.update({prefix + "hip.swing": swing * np.sin(w), prefix + "knee.flex": 0.8 * fold,
                  prefix + "hock.flex": 0.8 * fold, prefix + "hind_paw.flex": 0.3 * fold})


def _gait(t, freq, phase, side, lags, swing, lift):
    """Four legs with footfall lags (cycle fractions) {"LF", "RF", "LH", "RH"}; side -1 mirrors."""
    d = {}
    for key, lag in lags.items():
        left = (key[0] == "L") == (side > 0)
        _leg(d, "left_" if left else "right_", "front" if key[1] == "F" else "hind",
             2 * np.pi * (freq * t - lag) + phase, swing, lift)
    return d


@generic.family(freq=0.9)
def walk(t, amp, freq, phase, side):
    # 4-beat lateral sequence: left hind, left fore, right hind, right fore
    d = _gait(t, freq, phase, side, {"LH": 0.0, "LF": 0.25, "RH": 0.5, "RF": 0.75}, 0.3 * amp, 0.6 * amp)
    w = 2 * np.pi * freq * t + phase
    d["neck1.flex"] = 0.06 * amp * np.sin(2 * w)  # the head nods twice a stride
    return d, np.stack([0 * t, 0.014 * MEAN_WITHERS * amp * np.cos(2 * w), 0 * t], axis=1)


@generic.family(freq=1.5)
def trot(t, amp, freq, phase, side):
    # diagonal pairs in unison: left fore with right hind, then right fore with left hind
    d = _gait(t, freq, phase, side, {"LF": 0.0, "RH": 0.0, "RF": 0.5, "LH": 0.5}, 0.38 * amp, 0.9 * amp)
    w = 2 * np.pi * freq * t + phase
    d["spine.side"] = 0.04 * amp * np.sin(w)
    # a suspension after each diagonal push: the body rises twice a stride
    return d, np.stack([0 * t, 0.03 * MEAN_WITHERS * amp * np.cos(2 * w), 0 * t], axis=1)


@generic.family(freq=1.6)
def gallop(t, amp, freq, phase, side):
    # transverse gallop, left lead: right hind, left hind, right fore, left fore, suspension
    d = _gait(t, freq, phase, side, {"RH": 0.0, "LH": 0.1, "RF": 0.38, "LF": 0.48}, 0.5 * amp, 0.85 * amp)
    gather = np.sin(2 * np.pi * (freq * t - 0.05) + phase)  # hind legs forward: the back rounds
    d.update({"spine.flex": 0.25 * amp * gather, "chest.flex": 0.15 * amp * gather,
              "pelvis.pitch": 0.08 * amp * gather, "tail1.lift": 0.2 + 0.15 * amp * gather,
              "neck1.flex": -0.2 * amp * gather})  # the head counters the back
    # one suspension per stride, with the legs gathered under the body
    return d, np.stack([0 * t, MEAN_WITHERS * amp * (0.01 + 0.03 * gather), 0 * t], axis=1)


@generic.family(freq=0.25)
def sit(t, amp, freq, phase, side):
    c = raised_cosine(t, freq, phase)
    c = c * c * (3 - 2 * c)  # linger sitting and standing
    pitch = 0.55 * amp * c  # the body tips nose-up about the pelvis
    # the hind legs fold under, the forelegs stay upright, the head stays level
    d = {"pelvis.pitch": pitch, "neck1.flex": 0.25 * amp * c, "head.flex": 0.4 * amp * c}
    for p in ("left_", "right_"):
        d.update({p + "hip.swing": 0.65 * amp * c, p + "knee.flex": 1.6 * amp * c, p + "hock.flex": 1.6 * amp * c,
                  p + "hind_paw.flex": 0.7 * amp * c, p + "shoulder.swing": -pitch})
    d.update({f"tail{i}.lift": (0.5 - 0.1 * i) * amp * c for i in (1, 2, 3)})  # the tail lies on the floor
    # Lower the body so the fore paws stay on the floor (the shoulder rises as the body tips).
    return d, np.stack([0 * t, -0.34 * MEAN_WITHERS * amp * c, 0 * t], axis=1)


@generic.family(freq=0.35)
def head_turn(t, amp, freq, phase, side):
    w = 2 * np.pi * freq * t + phase
    turn = amp * side * np.sin(w)
    d = {"neck1.turn": 0.45 * turn, "neck2.turn": 0.45 * turn, "head.turn": 0.5 * turn,
         "head.tilt": 0.2 * turn, "neck1.flex": 0.15 * amp * (0.5 - 0.5 * np.cos(2 * w))}
    return d, np.zeros((len(t), 3))


@generic.family(freq=1.6)
def tail_wag(t, amp, freq, phase, side):
    w = 2 * np.pi * freq * t + phase
    # a wave running down the tail, raised happily; the rump sways against it
    d = {f"tail{i}.wag": (0.3 + 0.08 * i) * amp * side * np.sin(w - 0.6 * (i - 1)) for i in (1, 2, 3)}
    d.update({"tail1.lift": np.full_like(t, 0.5 * amp), "tail2.lift": np.full_like(t, 0.2 * amp),
              "pelvis.yaw": -0.05 * amp * side * np.sin(w)})
    return d, np.zeros((len(t), 3))


FAMILIES = {f.name: f for f in (walk, trot, gallop, sit, head_turn, tail_wag)}
SEEN_FAMILIES = ("walk", "trot", "sit", "tail_wag")
#: Never seen in training: a new gait and a new kind of movement.
UNSEEN_FAMILIES = ("gallop", "head_turn")


class Motion(generic.Motion, library=FAMILIES, seen=SEEN_FAMILIES, dof_table=DOFS, to_rotations=dofs_to_rotations,
             joints=(JOINT_NAMES, PARENTS)):
    """One sampled quadruped motion: a family of FAMILIES and its parameters (amp, freq Hz, phase rad, side +-1)."""


#: sample_motion(rng, families=SEEN_FAMILIES) -> Motion: amplitude, speed, phase and side (`Motion.sample`).
sample_motion = Motion.sample
#: pose(template, shape, motion, times=None, rotations=None, with_joints=False) -> (T, N, 3) metres (data_gen.pose).
pose = posing(shaped_rest)
