"""The human's degrees of freedom and motion library: 13 named families of joint-angle trajectories.

A motion drives the human's anatomical degrees of freedom (`DOFS`: hip flexion, knee
flexion, shoulder abduction, ...), each a rotation about a fixed axis of a joint's rest
frame within an anatomical range that every family respects (tests/test_motions.py). A
positive angle is the movement the DOF's name says (flexion forward, abduction outward) on
either side: right-side axes are the mirror images of the left's (`data_gen.dofs`). Every
family is a smooth function of time (sums of sinusoids and smooth envelopes), sampled at 30
fps, with random amplitude, speed, phase and side (`sample_motion`).

The split is fixed (`SEEN_FAMILIES` train and test on held-out parameter seeds,
`UNSEEN_FAMILIES` test only).

Dimensions: T frames, J = 22 joints.
"""
from __future__ import annotations

import numpy as np

from ... import motions as generic
from ...dofs import compose_rotations, mirrored_dofs
from ...motions import raised_cosine
from ...pose import posing
from .shape import shaped_rest
from .template import JOINT_INDEX, JOINT_NAMES, PARENTS

_S = np.sqrt(0.5)

# (joint, dof) -> (axis for the LEFT side / the midline, (low, high) radians)
_LEFT_DOFS = {
    ("hip", "flex"): ((-1, 0, 0), (-0.5, 2.0)),
    ("hip", "abduct"): ((0, 0, 1), (-0.3, 0.9)),
    ("hip", "twist"): ((0, 1, 0), (-0.5, 0.6)),
    ("knee", "flex"): ((1, 0, 0), (0.0, 2.3)),
    ("ankle", "flex"): ((-1, 0, 0), (-0.7, 0.4)),   # positive: toes up (dorsiflexion)
    ("foot", "flex"): ((-1, 0, 0), (-0.4, 0.8)),
    ("collar", "elevate"): ((0, 0, 1), (-0.15, 0.35)),
    ("collar", "protract"): ((0, -1, 0), (-0.25, 0.3)),
    ("shoulder", "abduct"): ((0, 0, 1), (-0.9, 2.2)),   # 0 is the A-pose, 45 deg down
    ("shoulder", "flex"): ((-1, 0, 0), (-0.6, 2.0)),
    ("shoulder", "hflex"): ((0, -1, 0), (-0.6, 1.3)),   # horizontal flexion, forward
    ("shoulder", "twist"): ((_S, -_S, 0), (-0.6, 0.6)),
    ("elbow", "flex"): ((-_S, -_S, 0), (0.0, 2.4)),     # forearm towards the front
    ("wrist", "flex"): ((0, 0, 1), (-0.8, 0.8)),
}
_MID_DOFS = {
    ("pelvis", "flex"): ((1, 0, 0), (-0.4, 1.4)),  # root: a whole-body forward pitch
    ("pelvis", "side"): ((0, 0, -1), (-0.4, 0.4)),
    ("pelvis", "twist"): ((0, 1, 0), (-0.8, 0.8)),
    **{(s, "flex"): ((1, 0, 0), (-0.3, 0.6)) for s in ("spine1", "spine2", "spine3")},
    **{(s, "side"): ((0, 0, -1), (-0.35, 0.35)) for s in ("spine1", "spine2", "spine3")},
    **{(s, "twist"): ((0, 1, 0), (-0.4, 0.4)) for s in ("spine1", "spine2", "spine3")},
    ("neck", "flex"): ((1, 0, 0), (-0.6, 0.7)),
    ("neck", "side"): ((0, 0, -1), (-0.5, 0.5)),
    ("neck", "twist"): ((0, 1, 0), (-0.7, 0.7)),
    ("head", "flex"): ((1, 0, 0), (-0.5, 0.5)),
}

#: "joint.dof" -> (unit axis in the joint's rest frame, (low, high) radians).
DOFS: dict[str, tuple[np.ndarray, tuple[float, float]]] = mirrored_dofs(_MID_DOFS, _LEFT_DOFS)


def dofs_to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
    """Joint rotations (T, J, 3, 3) from {"joint.dof": (T,) radians}, composed in `DOFS` order."""
    return compose_rotations(dofs, num_frames, DOFS, JOINT_INDEX, len(JOINT_NAMES))


# ---- the families ---------------------------------------------------------------------
# Each family takes times (T,) s and its parameters and returns ({dof: (T,) radians}, root (T, 3) m).

def _lr(side):
    """(this side, other side) joint prefixes for side = +1 (left) or -1 (right)."""
    return ("left_", "right_") if side > 0 else ("right_", "left_")


def _gait(t, amp, freq, phase, stride, knee, arm, bob, lean):
    w = 2 * np.pi * freq * t + phase
    s = np.sin(w)
    d = {
        "left_hip.flex": stride * amp * s + 0.1,
        "right_hip.flex": -stride * amp * s + 0.1,
        # the knee bends on the swing, when the hip moves forward
        "left_knee.flex": knee * amp * (0.55 + 0.45 * np.sin(w + 1.2)),
        "right_knee.flex": knee * amp * (0.55 + 0.45 * np.sin(w + 1.2 + np.pi)),
        "left_ankle.flex": 0.15 * amp * np.sin(w + 0.6),
        "right_ankle.flex": -0.15 * amp * np.sin(w + 0.6),
        "left_shoulder.abduct": np.full_like(t, -0.55),
        "right_shoulder.abduct": np.full_like(t, -0.55),
        "left_shoulder.flex": -arm * amp * s,
        "right_shoulder.flex": arm * amp * s,
        "left_elbow.flex": 0.35 + 0.25 * amp * (1 - s),
        "right_elbow.flex": 0.35 + 0.25 * amp * (1 + s),
        "pelvis.twist": 0.1 * amp * s,
        "spine2.twist": -0.1 * amp * s,
        "spine1.flex": np.full_like(t, lean),
    }
    # the body rises twice a cycle, at each mid-stance
    root = np.stack([0 * t, bob * (0.5 + 0.5 * np.cos(2 * w)), 0 * t], axis=1)
    return d, root


@generic.family(freq=0.9)
def walk(t, amp, freq, phase, side):
    return _gait(t, amp, freq, phase, stride=0.45, knee=0.7, arm=0.35, bob=0.03, lean=0.05)


@generic.family(freq=1.35)
def run(t, amp, freq, phase, side):
    d, root = _gait(t, amp, freq, phase, stride=0.58, knee=1.5, arm=0.6, bob=0.07, lean=0.2)
    d["left_elbow.flex"] = d["left_elbow.flex"] * 0 + 1.4
    d["right_elbow.flex"] = d["right_elbow.flex"] * 0 + 1.4
    return d, root


@generic.family(freq=0.8)
def jumping_jacks(t, amp, freq, phase, side):
    c = raised_cosine(t, freq, phase)   # 0 closed .. 1 open
    d = {
        "left_shoulder.abduct": -0.55 + 2.45 * amp * c,
        "right_shoulder.abduct": -0.55 + 2.45 * amp * c,
        "left_hip.abduct": 0.45 * amp * c,
        "right_hip.abduct": 0.45 * amp * c,
        "left_elbow.flex": 0.2 + 0.2 * c,
        "right_elbow.flex": 0.2 + 0.2 * c,
    }
    return d, np.stack([0 * t, 0.08 * amp * np.sin(np.pi * c), 0 * t], axis=1)


@generic.family(freq=0.4)
def squat(t, amp, freq, phase, side):
    c = raised_cosine(t, freq, phase)   # 0 standing .. 1 down
    d = {
        "left_hip.flex": 1.5 * amp * c, "right_hip.flex": 1.5 * amp * c,
        "left_knee.flex": 1.8 * amp * c, "right_knee.flex": 1.8 * amp * c,
        "left_ankle.flex": 0.35 * amp * c, "right_ankle.flex": 0.35 * amp * c,
        "pelvis.flex": 0.35 * amp * c,
        "left_shoulder.abduct": -0.55 + 0.1 * c, "right_shoulder.abduct": -0.55 + 0.1 * c,
        "left_shoulder.flex": 1.5 * amp * c, "right_shoulder.flex": 1.5 * amp * c,
    }
    return d, np.stack([0 * t, -0.35 * amp * c, 0 * t], axis=1)


@generic.family(freq=1.3)
def wave(t, amp, freq, phase, side):
    me, other = _lr(side)
    w = 2 * np.pi * freq * t + phase
    d = {
        me + "shoulder.abduct": 1.6 + 0.15 * np.sin(0.5 * w),
        me + "elbow.flex": 1.2 + 0.4 * amp * np.sin(w),
        me + "wrist.flex": 0.4 * amp * np.sin(w + 0.5),
        other + "shoulder.abduct": np.full_like(t, -0.55),
        "neck.side": 0.1 * np.sin(0.5 * w) * side,
    }
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.7)
def punch(t, amp, freq, phase, side):
    w = 2 * np.pi * freq * t + phase
    # each arm extends in turn (a squared half-sine keeps the motion smooth)
    left = np.clip(np.sin(w), 0, 1) ** 2
    right = np.clip(-np.sin(w), 0, 1) ** 2
    d = {"pelvis.twist": 0.25 * amp * (right - left) * side, "spine2.twist": 0.15 * amp * (right - left) * side}
    for p, e in (("left_", left), ("right_", right)):
        d[p + "shoulder.abduct"] = np.full_like(t, -0.6)
        d[p + "shoulder.flex"] = 0.9 + 0.65 * amp * e
        d[p + "elbow.flex"] = 1.9 - 1.7 * amp * e
    d["left_knee.flex"] = np.full_like(t, 0.25)
    d["right_knee.flex"] = np.full_like(t, 0.25)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.8)
def arm_circles(t, amp, freq, phase, side):
    w = 2 * np.pi * freq * t + phase
    d = {}
    for p in ("left_", "right_"):
        d[p + "shoulder.abduct"] = 0.75 + 0.4 * amp * np.sin(w)
        d[p + "shoulder.hflex"] = 0.3 + 0.4 * amp * np.cos(w) * side
        d[p + "elbow.flex"] = np.full_like(t, 0.1)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.5)
def twist(t, amp, freq, phase, side):
    s = np.sin(2 * np.pi * freq * t + phase)
    d = {
        "spine1.twist": 0.3 * amp * s, "spine2.twist": 0.3 * amp * s, "spine3.twist": 0.25 * amp * s,
        "neck.twist": 0.3 * amp * s,
        "left_shoulder.abduct": np.full_like(t, 0.5), "right_shoulder.abduct": np.full_like(t, 0.5),
        "left_elbow.flex": np.full_like(t, 1.2), "right_elbow.flex": np.full_like(t, 1.2),
    }
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.35)
def side_bend(t, amp, freq, phase, side):
    s = np.sin(2 * np.pi * freq * t + phase)
    me, other = _lr(side)
    d = {f"spine{i}.side": 0.28 * amp * s for i in (1, 2, 3)}
    d["neck.side"] = 0.2 * amp * s
    # the arm on the far side reaches over the head
    d[me + "shoulder.abduct"] = -0.5 + 1.0 * amp * np.clip(-s, 0, 1)
    d[other + "shoulder.abduct"] = -0.5 + 1.0 * amp * np.clip(s, 0, 1)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.35)
def lunge(t, amp, freq, phase, side):
    me, other = _lr(side)
    c = raised_cosine(t, freq, phase)
    d = {
        me + "hip.flex": 1.2 * amp * c, me + "knee.flex": 1.3 * amp * c,
        other + "hip.flex": -0.4 * amp * c, other + "knee.flex": 1.2 * amp * c,
        other + "ankle.flex": -0.3 * amp * c,
        "left_shoulder.abduct": -0.3 + 0 * t, "right_shoulder.abduct": -0.3 + 0 * t,
        "spine1.flex": -0.1 * amp * c,
    }
    return d, np.stack([0 * t, -0.25 * amp * c, 0 * t], axis=1)


@generic.family(freq=0.6)
def kick(t, amp, freq, phase, side):
    me, other = _lr(side)
    w = 2 * np.pi * freq * t + phase
    e = np.clip(np.sin(w), 0, 1) ** 1.5
    d = {
        me + "hip.flex": -0.2 + 1.6 * amp * e,
        me + "knee.flex": 1.2 * (1 - e) * (0.5 + 0.5 * np.cos(w)) + 0.1,
        me + "ankle.flex": -0.5 * e,
        other + "knee.flex": 0.2 + 0.15 * e,
        "pelvis.flex": -0.15 * e, "spine2.flex": 0.2 * e,
        "left_shoulder.abduct": 0.2 * e - 0.3, "right_shoulder.abduct": 0.2 * e - 0.3,
        me + "shoulder.flex": -0.4 * e, other + "shoulder.flex": 0.6 * e,
    }
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.3)
def bow(t, amp, freq, phase, side):
    c = raised_cosine(t, freq, phase)
    d = {
        "pelvis.flex": 0.8 * amp * c, "spine1.flex": 0.25 * amp * c, "spine2.flex": 0.2 * amp * c,
        "neck.flex": 0.3 * amp * c,
        # the bow is a hip flexion: the legs stay near upright while the root pitches
        "left_hip.flex": 0.7 * amp * c, "right_hip.flex": 0.7 * amp * c,
        "left_shoulder.abduct": -0.55 + 0 * t, "right_shoulder.abduct": -0.55 + 0 * t,
        "left_shoulder.flex": 0.6 * amp * c, "right_shoulder.flex": 0.6 * amp * c,
    }
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.7)
def jump(t, amp, freq, phase, side):
    w = 2 * np.pi * freq * t + phase
    crouch = (0.5 - 0.5 * np.cos(w)) ** 2          # load, then extend
    air = np.clip(np.sin(w - 2.0), 0, 1) ** 2       # airborne part of the cycle
    d = {
        "left_hip.flex": 1.0 * amp * crouch + 0.2 * air, "right_hip.flex": 1.0 * amp * crouch + 0.2 * air,
        "left_knee.flex": 1.4 * amp * crouch + 0.4 * air, "right_knee.flex": 1.4 * amp * crouch + 0.4 * air,
        "left_ankle.flex": 0.3 * crouch - 0.5 * air, "right_ankle.flex": 0.3 * crouch - 0.5 * air,
        "pelvis.flex": 0.3 * amp * crouch,
        "left_shoulder.flex": -0.5 * crouch + 1.8 * amp * air, "right_shoulder.flex": -0.5 * crouch + 1.8 * amp * air,
        "left_shoulder.abduct": -0.6 + 0 * t, "right_shoulder.abduct": -0.6 + 0 * t,
    }
    return d, np.stack([0 * t, -0.25 * amp * crouch + 0.3 * amp * air, 0 * t], axis=1)


#: Family name -> `Family` (function and typical frequency).
FAMILIES = {f.name: f for f in (
    walk, run, jumping_jacks, squat, wave, punch, arm_circles, twist, side_bend, lunge,
    kick, bow, jump,
)}
#: Families used for training (and tested on held-out parameter seeds).
SEEN_FAMILIES = ("walk", "run", "jumping_jacks", "squat", "wave", "punch", "arm_circles",
                 "twist", "side_bend", "lunge")
#: Families never seen in training: the "unseen motions" test split.
UNSEEN_FAMILIES = ("kick", "bow", "jump")


class Motion(generic.Motion, library=FAMILIES, seen=SEEN_FAMILIES, dof_table=DOFS, to_rotations=dofs_to_rotations,
             joints=(JOINT_NAMES, PARENTS)):
    """One sampled human motion: a family of FAMILIES and its parameters (amp, freq Hz, phase rad, side +-1)."""


#: sample_motion(rng, families=SEEN_FAMILIES) -> Motion: amplitude, speed, phase and side (`Motion.sample`).
sample_motion = Motion.sample
#: pose(template, shape, motion, times=None, rotations=None, with_joints=False) -> (T, N, 3) metres (data_gen.pose).
pose = posing(shaped_rest)
