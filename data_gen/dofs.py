"""Anatomical degrees of freedom (DOFs): each a rotation about a fixed axis of a joint's rest frame.

A positive angle is the movement the DOF's name says (flexion forward, abduction outward) on
either side: right-side axes are the mirror images of the left's. Each DOF has an anatomical
range (radians) that every motion family must respect (tests/test_motions.py).

Dimensions: T frames, J joints.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .skeleton import JOINT_INDEX, JOINT_NAMES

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


def _mirror_axis(axis):
    # An axis is a pseudo-vector: under x -> -x it maps to (x, -y, -z).
    return (axis[0], -axis[1], -axis[2])


#: "joint.dof" -> (unit axis in the joint's rest frame, (low, high) radians).
DOFS: dict[str, tuple[np.ndarray, tuple[float, float]]] = {}
for (j, d), (axis, lim) in _MID_DOFS.items():
    DOFS[f"{j}.{d}"] = (np.asarray(axis, float), lim)
for (j, d), (axis, lim) in _LEFT_DOFS.items():
    DOFS[f"left_{j}.{d}"] = (np.asarray(axis, float), lim)
    DOFS[f"right_{j}.{d}"] = (np.asarray(_mirror_axis(axis), float), lim)


def compose_rotations(dofs: dict[str, np.ndarray], num_frames: int, table: dict, joint_index: dict,
                      num_joints: int) -> np.ndarray:
    """Joint rotations (T, J, 3, 3) from DOF trajectories {"joint.dof": (T,) radians}, for any skeleton.

    A joint's DOFs compose in the order of `table` ("joint.dof" -> (axis, limits)), flexion
    last, so it acts on the already abducted and twisted limb, as a rotation in the rest frame.
    """
    rot = np.tile(np.eye(3), (num_frames, num_joints, 1, 1))
    unknown = set(dofs) - set(table)
    if unknown:
        raise KeyError(f"unknown DOFs {sorted(unknown)}; known: {sorted(table)}")
    for name, (axis, _) in table.items():  # fixed order, whatever order the motion used
        if name in dofs:
            j = joint_index[name.split(".")[0]]
            r = Rotation.from_rotvec(np.outer(np.broadcast_to(dofs[name], num_frames), axis)).as_matrix()
            rot[:, j] = r @ rot[:, j]
    return rot


def dofs_to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
    """The human's joint rotations (T, J, 3, 3) from its DOF trajectories (see compose_rotations)."""
    return compose_rotations(dofs, num_frames, DOFS, JOINT_INDEX, len(JOINT_NAMES))
