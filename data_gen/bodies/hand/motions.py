"""The hand's degrees of freedom and motion library: fist, point, grasp, spread, wave, count, pinch, tap.

Each DOF is a rotation about a fixed axis of a joint's rest frame within an anatomical range
(radians) that every family respects (tests/test_hand.py); a joint's DOFs compose in `DOFS`
order, flexion last. Every family is a smooth function of time with random amplitude,
speed, phase and side (`sample_motion`); the split into seen and unseen families is fixed.

Dimensions: T frames, J = 16 joints.
"""
from __future__ import annotations

import numpy as np

from ... import motions as generic
from ...dofs import compose_rotations
from ...motions import raised_cosine
from ...pose import posing
from .shape import shaped_rest
from .template import FINGER_GEOMETRY, FINGERS, JOINT_NAMES, PARENTS, THUMB_DIR, J, finger_dir, unit


def _bend_axis(direction, towards) -> np.ndarray:
    """The axis about which a positive angle turns `direction` towards `towards` (unit)."""
    d = unit(direction)
    b = unit(np.asarray(towards, dtype=np.float64) - (np.dot(towards, d)) * d)
    return np.cross(d, b)


def _dof_table() -> dict:
    # Per joint, DOFs compose in table order, flexion last (it acts on the abducted digit).
    table = {"wrist.deviate": ((0.0, 0.0, -1.0), (-0.35, 0.55)),  # positive: ulnar, towards the pinky
             "wrist.flex": ((-1.0, 0.0, 0.0), (-1.1, 1.2))}       # positive: palm-wards
    # positive abduction: away from the middle finger (the middle's: towards the thumb)
    abduct = {"index": (1, (-0.3, 0.35)), "middle": (1, (-0.25, 0.25)),
              "ring": (-1, (-0.3, 0.3)), "pinky": (-1, (-0.3, 0.45))}
    for f, (_, angle, _, _) in FINGER_GEOMETRY.items():
        flex = _bend_axis(finger_dir(angle), (0.0, 0.0, -1.0))  # curl towards the palm (-Z)
        table[f"{f}_mcp.abduct"] = ((0.0, 0.0, float(abduct[f][0])), abduct[f][1])
        for j, lim in (("mcp", (-0.35, 1.6)), ("pip", (0.0, 1.9)), ("dip", (-0.1, 1.3))):
            table[f"{f}_{j}.flex"] = (flex, lim)
    # The thumb: opposition is a pronation about the metacarpal, palmar abduction lifts it
    # off the palm plane (-Z), flexion sweeps it across the palm (+X); its pad bends
    # towards the palm's centre.
    table["thumb_cmc.oppose"] = (-THUMB_DIR, (-0.2, 1.0))
    table["thumb_cmc.abduct"] = (_bend_axis(THUMB_DIR, (0.0, 0.0, -1.0)), (-0.2, 0.9))
    table["thumb_cmc.flex"] = (_bend_axis(THUMB_DIR, (1.0, 0.0, 0.0)), (-0.45, 0.8))
    pad = (0.8, 0.0, -0.6)
    table["thumb_mcp.flex"] = (_bend_axis(THUMB_DIR, pad), (-0.2, 1.0))
    table["thumb_ip.flex"] = (_bend_axis(THUMB_DIR, pad), (-0.3, 1.4))
    return {k: (unit(a), lim) for k, (a, lim) in table.items()}


#: "joint.dof" -> (unit axis in the joint's rest frame, (low, high) radians).
DOFS: dict[str, tuple[np.ndarray, tuple[float, float]]] = _dof_table()


def dofs_to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
    """Joint rotations (T, J, 3, 3) from {"joint.dof": (T,) radians}, composed in `DOFS` order."""
    return compose_rotations(dofs, num_frames, DOFS, J, len(JOINT_NAMES))


# ---- the families ---------------------------------------------------------------------
# Each takes times (T,) and its parameters and returns ({dof: (T,) radians}, root (T, 3) m).

def _step(x):
    """A C2 smooth step from 0 (x <= 0) to 1 (x >= 1)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10 - 15 * x + 6 * x * x)


def _curl(d, finger, c, mcp, pip, dip):
    d[f"{finger}_mcp.flex"], d[f"{finger}_pip.flex"], d[f"{finger}_dip.flex"] = mcp * c, pip * c, dip * c
    return d


def _thumb(d, c, oppose, abduct, flex, mcp, ip):
    d.update({"thumb_cmc.oppose": oppose * c, "thumb_cmc.abduct": abduct * c, "thumb_cmc.flex": flex * c,
              "thumb_mcp.flex": mcp * c, "thumb_ip.flex": ip * c})
    return d


def _tuck(d, c):
    """The thumb folded over the curled index and middle fingers (c = 0 .. 1)."""
    return _thumb(d, c, 0.55, 0.45, 0.1, 0.9, 0.65)


@generic.family(freq=0.5)
def fist(t, amp, freq, phase, side):
    d = _tuck({}, amp * raised_cosine(t, freq, phase))
    for i, f in enumerate(("pinky", "ring", "middle", "index")):  # the pinky leads, a little
        _curl(d, f, amp * raised_cosine(t - 0.06 * i, freq, phase), 1.45, 1.7, 1.0)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.4)
def point(t, amp, freq, phase, side):
    c = amp * raised_cosine(t, freq, phase)
    d = _tuck({"index_mcp.flex": 0.1 * c, "index_pip.flex": 0.05 * c, "wrist.flex": 0.2 * c,
               "wrist.deviate": 0.1 * side * c}, c)
    for f in ("middle", "ring", "pinky"):
        _curl(d, f, c, 1.45, 1.7, 1.0)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.4)
def grasp(t, amp, freq, phase, side):
    """A cylindrical power grasp (a ~4 cm bar), the thumb opposed around it."""
    c = amp * raised_cosine(t, freq, phase)
    d = _thumb({"wrist.flex": -0.2 * c, "wrist.deviate": 0.15 * c}, c, 0.7, 0.5, 0.45, 0.1, 0.6)
    for f in FINGERS:
        _curl(d, f, c, 0.9, 1.15, 0.6)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.5)
def spread(t, amp, freq, phase, side):
    c = amp * raised_cosine(t, freq, phase)  # 0: fingers together .. 1: splayed, and a little extended
    d = {"index_mcp.abduct": -0.17 + 0.5 * c, "middle_mcp.abduct": -0.02 + 0.06 * c,
         "ring_mcp.abduct": -0.15 + 0.42 * c, "pinky_mcp.abduct": -0.3 + 0.7 * c, "thumb_cmc.flex": 0.15 - 0.55 * c}
    d.update({f"{f}_mcp.flex": 0.1 - 0.3 * c for f in FINGERS})
    return d, np.zeros((len(t), 3))


@generic.family(freq=1.2)
def wave(t, amp, freq, phase, side):
    """Waving goodbye: the wrist swings side to side, the open fingers lag a little."""
    w = 2 * np.pi * freq * t + phase
    d = {"wrist.deviate": 0.12 + 0.4 * amp * side * np.sin(w), "wrist.flex": 0.15 * amp * np.sin(w + 0.6)}
    for f in FINGERS:
        _curl(d, f, 0.5 + 0.5 * amp * np.sin(w - 0.8), 0.2, 0.15, 0.1)
    return d, np.stack([0.015 * amp * side * np.sin(w), 0 * t, 0 * t], axis=1)


@generic.family(freq=0.25)
def count(t, amp, freq, phase, side):
    """From a fist the digits rise one after another (index first; thumb first for side = -1), then close."""
    u = np.mod(freq * t + phase / (2 * np.pi), 1.0)
    order = ("index", "middle", "ring", "pinky")
    order = order + ("thumb",) if side > 0 else ("thumb",) + order
    close = _step((u - 0.84) / 0.13)  # 0 at u = 0 and 1 as u -> 1, so cycles join smoothly
    d = {}
    for i, f in enumerate(order):
        curl = amp * (1.0 - _step((u - 0.06 - 0.15 * i) / 0.13) * (1.0 - close))
        if f == "thumb":
            _tuck(d, curl)
        else:
            _curl(d, f, curl, 1.45, 1.7, 1.0)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.5)
def pinch(t, amp, freq, phase, side):
    """The thumb and index tips meet, the other fingers follow loosely."""
    c = amp * raised_cosine(t, freq, phase)
    d = _curl(_thumb({}, c, 0.55, 0.35, 0.3, 0.05, 0.7), "index", c, 0.75, 0.9, 0.5)
    for f, k in (("middle", 0.4), ("ring", 0.5), ("pinky", 0.6)):
        _curl(d, f, c, k, 0.8 * k, 0.5 * k)
    return d, np.zeros((len(t), 3))


@generic.family(freq=0.8)
def tap(t, amp, freq, phase, side):
    """Fingers tapping on a table in turn, pinky to index (index to pinky for side = -1)."""
    d = {"wrist.flex": 0.25 + 0 * t}
    for i, f in enumerate(("pinky", "ring", "middle", "index")[::1 if side > 0 else -1]):
        s = np.sin(2 * np.pi * freq * t + phase - 0.5 * np.pi * i)
        _curl(d, f, 0.2 + 0.6 * amp * np.clip(s, 0.0, 1.0) ** 2, 1.0, 0.6, 0.3)
    return d, np.zeros((len(t), 3))


FAMILIES = {f.name: f for f in (fist, point, grasp, spread, wave, count, pinch, tap)}
#: Families used for training (and tested on held-out parameter seeds); the unseen are test only.
SEEN_FAMILIES = ("fist", "point", "spread", "wave", "pinch", "tap")
UNSEEN_FAMILIES = ("count", "grasp")


class Motion(generic.Motion, library=FAMILIES, seen=SEEN_FAMILIES, dof_table=DOFS, to_rotations=dofs_to_rotations,
             joints=(JOINT_NAMES, PARENTS)):
    """One sampled hand motion: a family of FAMILIES and its parameters (amp, freq Hz, phase rad, side +-1)."""


#: sample_motion(rng, families=SEEN_FAMILIES) -> Motion: amplitude, speed, phase and side (`Motion.sample`).
sample_motion = Motion.sample
#: pose(template, shape, motion, times=None, rotations=None, with_joints=False) -> (T, N, 3) metres (data_gen.pose).
pose = posing(shaped_rest)
