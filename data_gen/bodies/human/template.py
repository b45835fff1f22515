"""The human's template: SMPL's 22-joint layout, one closed triangle mesh (`humanoid`).

The body is a smooth union of round cones and ellipsoids around the rest skeleton (an
A-pose, arms 45 degrees down, so limbs stay apart for meshing and skinning), meshed by
marching cubes and decimated with quadric error metrics to an exact vertex count. Skinning
weights come from the same primitives (see `sdf.owner_softmax`). The detailed resolution
adds cloth-like folds on the torso, arms and legs. Nothing is downloaded.

Dimensions: N vertices, F faces, J = 22 joints.
"""
from __future__ import annotations

import functools

import numpy as np

from ...remesh import extremity_mask as _extremity_mask
from ...sdf import Ellipsoid, RoundCone
from ...skeleton import Skeleton
from ...template import Resolution, Template, build_template

NAME = "human"
#: SMPL's first 22 joints, in SMPL's order (the hands are mittens, so no finger joints).
JOINT_NAMES = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee",
    "spine2", "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot",
    "neck", "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist",
)
#: Parent of each joint (-1 for the root), SMPL's kinematic tree.
PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19)
JOINT_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}
J = JOINT_INDEX

#: Vertex counts per resolution: a CPU tutorial size, SMPL's count, MG-cloth's scale.
RESOLUTIONS = {
    "small": Resolution(vertices=1200, spacing=0.008),
    "smpl": Resolution(vertices=6890, spacing=0.006),
    "detailed": Resolution(vertices=28000, spacing=0.0035, fold_wavelength=0.05, fold_amplitude=0.003),
}
#: The resolution whose surface-diffused weights every other resolution copies.
WEIGHT_REFERENCE = "smpl"
#: The hands, head and feet: faces within EXTREMITY_RADIUS (m) of these rest joints, which
#: the `subdivided_extremities` variant refines (data_gen.variants).
EXTREMITIES = ("left_wrist", "right_wrist", "head", "left_ankle", "right_ankle")
EXTREMITY_RADIUS = 0.12

_SHOULDER = np.array([0.175, 1.425, -0.025])
_ARM_DIR = np.array([np.cos(np.pi / 4), -np.sin(np.pi / 4), 0.0])  # A-pose, 45 degrees down


def _mirror(p):
    return np.array([-p[0], p[1], p[2]])


def rest_skeleton() -> Skeleton:
    """The mean body's rest joints (J, 3), metres, feet on y = 0, facing +Z, left = +X."""
    left = {
        "left_hip": [0.09, 0.885, 0.0],
        "left_knee": [0.105, 0.49, 0.012],
        "left_ankle": [0.115, 0.085, -0.025],
        "left_foot": [0.12, 0.025, 0.11],
        "left_collar": [0.035, 1.435, -0.02],
        "left_shoulder": _SHOULDER,
        "left_elbow": _SHOULDER + 0.28 * _ARM_DIR,
        "left_wrist": _SHOULDER + 0.53 * _ARM_DIR,
    }
    joints = {
        "pelvis": [0.0, 0.95, 0.0],
        "spine1": [0.0, 1.06, -0.01],
        "spine2": [0.0, 1.19, -0.015],
        "spine3": [0.0, 1.32, -0.02],
        "neck": [0.0, 1.49, -0.025],
        "head": [0.0, 1.6, -0.005],
    }
    for name, p in left.items():
        joints[name] = np.asarray(p, dtype=np.float64)
        joints[name.replace("left", "right")] = _mirror(np.asarray(p, dtype=np.float64))
    rest = np.array([joints[n] for n in JOINT_NAMES], dtype=np.float64)
    return Skeleton(JOINT_NAMES, PARENTS, rest)


def _rotation_to(direction) -> np.ndarray:
    """A rotation whose Y column is `direction` (used to lay an ellipsoid along a bone)."""
    y = np.asarray(direction, dtype=np.float64)
    y = y / np.linalg.norm(y)
    z = np.array([0.0, 0.0, 1.0]) - y[2] * y
    z /= np.linalg.norm(z)
    return np.stack([np.cross(y, z), y, z], axis=1)


def primitives(skeleton: Skeleton, folds: bool = False) -> list:
    """The body's primitives for a rest skeleton, each owned by the joint that moves it."""
    r = {n: skeleton.rest_joints[i] for i, n in enumerate(skeleton.names)}
    prims = [
        # overlapping torso segments, tall enough that the union shows no waist grooves
        Ellipsoid((0.0, 0.94, -0.005), (0.155, 0.135, 0.105), J["pelvis"], folds=folds),
        Ellipsoid((0.0, 1.07, 0.0), (0.138, 0.14, 0.097), J["spine1"], folds=folds),
        Ellipsoid((0.0, 1.2, -0.01), (0.145, 0.14, 0.1), J["spine2"], folds=folds),
        Ellipsoid((0.0, 1.33, -0.015), (0.165, 0.13, 0.108), J["spine3"], folds=folds),
        RoundCone(tuple(r["spine3"] + [0, 0.1, -0.005]), tuple(r["head"]), 0.056, 0.05, J["neck"]),
        Ellipsoid(tuple(r["head"] + [0.0, 0.075, 0.02]), (0.074, 0.105, 0.092), J["head"]),
        # the nose keeps the face readable at a glance
        Ellipsoid(tuple(r["head"] + [0.0, 0.065, 0.107]), (0.014, 0.022, 0.016), J["head"]),
    ]
    for side in ("left", "right"):
        s = side + "_"
        hand_dir = r[s + "wrist"] - r[s + "elbow"]
        hand_dir /= np.linalg.norm(hand_dir)
        foot_dir = r[s + "foot"] - r[s + "ankle"]
        toe_tip = r[s + "foot"] + np.array([0.0, -0.005, 0.075])
        prims += [
            RoundCone(tuple(r[s + "collar"]), tuple(r[s + "shoulder"]), 0.055, 0.057, J[s + "collar"]),
            RoundCone(tuple(r[s + "shoulder"]), tuple(r[s + "elbow"]), 0.052, 0.038, J[s + "shoulder"], folds),
            RoundCone(tuple(r[s + "elbow"]), tuple(r[s + "wrist"]), 0.037, 0.026, J[s + "elbow"], folds),
            # a mitten hand, palm towards the thigh as in a relaxed stance
            Ellipsoid(tuple(r[s + "wrist"] + 0.085 * hand_dir), (0.022, 0.095, 0.045), J[s + "wrist"],
                      rotation=_rotation_to(hand_dir)),
            RoundCone(tuple(r[s + "hip"] + [0, 0.02, 0]), tuple(r[s + "knee"]), 0.082, 0.055, J[s + "hip"], folds),
            RoundCone(tuple(r[s + "knee"]), tuple(r[s + "ankle"]), 0.052, 0.036, J[s + "knee"], folds),
            RoundCone(tuple(r[s + "ankle"] - [0, 0.02, 0.035]), tuple(r[s + "foot"]), 0.04, 0.034, J[s + "ankle"]),
            Ellipsoid(tuple(r[s + "ankle"] + 0.55 * foot_dir - [0, 0.025, 0]), (0.045, 0.03, 0.085),
                      J[s + "ankle"]),
            RoundCone(tuple(r[s + "foot"]), tuple(toe_tip), 0.03, 0.024, J[s + "foot"]),
        ]
    return prims


@functools.lru_cache(maxsize=None)  # the cache key's repr of every primitive costs ~9 ms a call
def humanoid(resolution: str = "small") -> Template:
    """The humanoid template at a named resolution ("small", "smpl" or "detailed").

    Built once per process and cached on disk (see `template.cache_dir`); every shape and
    pose at one resolution shares this topology.
    """
    if resolution not in RESOLUTIONS:
        raise ValueError(f"resolution must be one of {sorted(RESOLUTIONS)}, got {resolution!r}")
    res = RESOLUTIONS[resolution]
    skeleton = rest_skeleton()
    reference = None if resolution == WEIGHT_REFERENCE else humanoid(WEIGHT_REFERENCE)
    return build_template(
        f"humanoid-{resolution}", skeleton, primitives(skeleton, folds=res.fold_amplitude > 0), res, reference
    )


#: Every body's template builder under one name (data_gen.domains).
template = humanoid


def extremity_mask(rest_vertices: np.ndarray, faces: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """(F,) bool: faces near the hands, head and feet of a shaped body at rest (vertices (N, 3), template order)."""
    return _extremity_mask(rest_vertices, faces, skeleton, EXTREMITIES, EXTREMITY_RADIUS)
