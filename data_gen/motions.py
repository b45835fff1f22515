"""The motion library: named families of joint-angle trajectories with random parameters.

A motion drives anatomical degrees of freedom (`dofs.DOFS`: hip flexion, knee flexion,
shoulder abduction, ...), each within its anatomical range. Every family is a smooth
function of time (sums of sinusoids and smooth envelopes), sampled at 30 fps.

The split is fixed (`SEEN_FAMILIES` train and test on held-out parameter seeds,
`UNSEEN_FAMILIES` test only).

Dimensions: T frames, J joints.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .dofs import DOFS, dofs_to_rotations
from .explore import EXPLORE, explore_dofs, sample_explore

FPS = 30.0

__all__ = ["DOFS", "dofs_to_rotations", "Motion", "FAMILIES", "SEEN_FAMILIES", "UNSEEN_FAMILIES", "sample_motion",
           "frame_times", "FPS"]


@dataclass(frozen=True)
class Motion:
    """One sampled motion: a family and its parameters, evaluated at any times.

    Attributes:
        family: the family's name, e.g. "walk".
        params: amplitude (x), frequency (Hz), phase (rad), side (+1 left / -1 right).
    """

    family: str
    params: dict = field(default_factory=dict)
    #: Family name -> function, and DOFs -> rotations: the human's here; the other domains
    #: (data_gen.hand, data_gen.quadruped) subclass Motion with their own.
    library: ClassVar[dict] = {}
    to_rotations: ClassVar = staticmethod(dofs_to_rotations)
    #: "joint.dof" -> (axis, (low, high) radians): what an exploring motion (data_gen.explore) moves.
    dof_table: ClassVar[dict] = DOFS

    @classmethod
    def typical_freq(cls, family: str) -> float:
        """The family's typical frequency, Hz: the `freq` default of its function, read by name."""
        return float(inspect.signature(cls.library[family]).parameters["freq"].default)

    @classmethod
    def typical(cls, family: str, **params) -> "Motion":
        """The family at its typical parameters (amp 1, `typical_freq`, phase 0, side +1), with overrides."""
        return cls(family, {"amp": 1.0, "freq": cls.typical_freq(family), "phase": 0.0, "side": 1, **params})

    def dofs(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """DOF trajectories {"joint.dof": (T,) radians} at times (T,) seconds."""
        times = np.asarray(times, dtype=np.float64)
        if self.family == EXPLORE:
            return explore_dofs(times, self.dof_table, **self.params)
        return self.library[self.family](times, **self.params)[0]

    def root_translation(self, times: np.ndarray) -> np.ndarray:
        """Root translation (T, 3), metres, for the domain's mean body (`pose` scales it)."""
        times = np.asarray(times, dtype=np.float64)
        if self.family == EXPLORE:  # on the spot; the meshes are centred anyway
            return np.zeros((len(times), 3))
        return self.library[self.family](times, **self.params)[1]

    def rotations(self, times: np.ndarray) -> np.ndarray:
        """Joint rotations (T, J, 3, 3) at times (T,) seconds."""
        return self.to_rotations(self.dofs(times), len(times))


def raised_cosine(t: np.ndarray, freq: float, phase: float) -> np.ndarray:
    """0 -> 1 -> 0 once per period: 0.5 - 0.5 cos(2 pi freq t + phase), shape of t (the families' one-shot cycle)."""
    return 0.5 - 0.5 * np.cos(2 * np.pi * freq * t + phase)


def frame_times(num_frames: int, start: float = 0.0, step: int = 1) -> np.ndarray:
    """Times (T,) in seconds of `num_frames` frames at 30 fps, every `step`-th frame."""
    return start + np.arange(num_frames) * step / FPS


# ---- the families -------------------------------------------------------------------
# Each takes times (T,) and its parameters and returns ({dof: (T,)}, root (T, 3)).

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


def walk(t, amp=1.0, freq=0.9, phase=0.0, side=1):
    return _gait(t, amp, freq, phase, stride=0.45, knee=0.7, arm=0.35, bob=0.03, lean=0.05)


def run(t, amp=1.0, freq=1.35, phase=0.0, side=1):
    d, root = _gait(t, amp, freq, phase, stride=0.58, knee=1.5, arm=0.6, bob=0.07, lean=0.2)
    d["left_elbow.flex"] = d["left_elbow.flex"] * 0 + 1.4
    d["right_elbow.flex"] = d["right_elbow.flex"] * 0 + 1.4
    return d, root


def jumping_jacks(t, amp=1.0, freq=0.8, phase=0.0, side=1):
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


def squat(t, amp=1.0, freq=0.4, phase=0.0, side=1):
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


def wave(t, amp=1.0, freq=1.3, phase=0.0, side=1):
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


def punch(t, amp=1.0, freq=0.7, phase=0.0, side=1):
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


def arm_circles(t, amp=1.0, freq=0.8, phase=0.0, side=1):
    w = 2 * np.pi * freq * t + phase
    d = {}
    for p in ("left_", "right_"):
        d[p + "shoulder.abduct"] = 0.75 + 0.4 * amp * np.sin(w)
        d[p + "shoulder.hflex"] = 0.3 + 0.4 * amp * np.cos(w) * side
        d[p + "elbow.flex"] = np.full_like(t, 0.1)
    return d, np.zeros((len(t), 3))


def twist(t, amp=1.0, freq=0.5, phase=0.0, side=1):
    s = np.sin(2 * np.pi * freq * t + phase)
    d = {
        "spine1.twist": 0.3 * amp * s, "spine2.twist": 0.3 * amp * s, "spine3.twist": 0.25 * amp * s,
        "neck.twist": 0.3 * amp * s,
        "left_shoulder.abduct": np.full_like(t, 0.5), "right_shoulder.abduct": np.full_like(t, 0.5),
        "left_elbow.flex": np.full_like(t, 1.2), "right_elbow.flex": np.full_like(t, 1.2),
    }
    return d, np.zeros((len(t), 3))


def side_bend(t, amp=1.0, freq=0.35, phase=0.0, side=1):
    s = np.sin(2 * np.pi * freq * t + phase)
    me, other = _lr(side)
    d = {f"spine{i}.side": 0.28 * amp * s for i in (1, 2, 3)}
    d["neck.side"] = 0.2 * amp * s
    # the arm on the far side reaches over the head
    d[me + "shoulder.abduct"] = -0.5 + 1.0 * amp * np.clip(-s, 0, 1)
    d[other + "shoulder.abduct"] = -0.5 + 1.0 * amp * np.clip(s, 0, 1)
    return d, np.zeros((len(t), 3))


def lunge(t, amp=1.0, freq=0.35, phase=0.0, side=1):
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


def kick(t, amp=1.0, freq=0.6, phase=0.0, side=1):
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


def bow(t, amp=1.0, freq=0.3, phase=0.0, side=1):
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


def jump(t, amp=1.0, freq=0.7, phase=0.0, side=1):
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


FAMILIES = {f.__name__: f for f in (
    walk, run, jumping_jacks, squat, wave, punch, arm_circles, twist, side_bend, lunge,
    kick, bow, jump,
)}
Motion.library = FAMILIES
#: Families used for training (and tested on held-out parameter seeds).
SEEN_FAMILIES = ("walk", "run", "jumping_jacks", "squat", "wave", "punch", "arm_circles",
                 "twist", "side_bend", "lunge")
#: Families never seen in training: the "unseen motions" test split.
UNSEEN_FAMILIES = ("kick", "bow", "jump")

#: Parameter ranges: amplitude factor, frequency factor (x the family's default), phase.
AMPLITUDE = (0.6, 1.0)
FREQUENCY = (0.8, 1.2)


def sample_motion(rng: np.random.Generator, families=SEEN_FAMILIES, motion: type = Motion) -> Motion:
    """A random motion from one of `families` of `motion`'s library: amplitude, speed, phase and side.

    `families` = (EXPLORE,) draws a training-only exploring motion instead (data_gen.explore).
    """
    family = families[rng.integers(len(families))]
    if family == EXPLORE:
        return sample_explore(rng, motion)
    default_freq = motion.typical_freq(family)
    params = {
        "amp": float(rng.uniform(*AMPLITUDE)),
        "freq": float(default_freq * rng.uniform(*FREQUENCY)),
        "phase": float(rng.uniform(0, 2 * np.pi)),
        "side": int(rng.choice([-1, 1])),
    }
    return motion(family, params)
