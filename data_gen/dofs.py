"""Anatomical degrees of freedom (DOFs), for any body: each a rotation about a fixed axis of a joint's rest frame.

A body's DOF table (`data_gen.bodies.<name>.motions.DOFS`) maps "joint.dof" -> (unit axis in
the joint's rest frame, (low, high) radians). A positive angle is the movement the DOF's
name says (flexion forward, abduction outward) on either side: right-side axes are the
mirror images of the left's (`mirrored_dofs`). Every motion family of a body must respect
its ranges (tests/test_motions.py, test_hand.py, test_quadruped.py).

Dimensions: T frames, J joints.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def mirror_axis(axis):
    """The right side's axis (3,) of a left-side DOF: an axis is a pseudo-vector, so x -> -x maps it to (x, -y, -z)."""
    return (axis[0], -axis[1], -axis[2])


def mirrored_dofs(midline: dict, left: dict) -> dict[str, tuple[np.ndarray, tuple[float, float]]]:
    """The DOF table of a left-right symmetric body.

    Args:
        midline: (joint, dof) -> (axis (3,), (low, high) radians) for the joints on the midline.
        left: the same for the left side, joint names without their "left_" prefix.

    Returns:
        "joint.dof" -> (axis as a float array (3,), limits): the midline's DOFs, then each
        left DOF followed by its right mirror. The order is the composition order of
        `compose_rotations` and the draw order of exploring motions, so it is part of the data.
    """
    table = {f"{j}.{d}": (np.asarray(axis, float), lim) for (j, d), (axis, lim) in midline.items()}
    for (j, d), (axis, lim) in left.items():
        table[f"left_{j}.{d}"] = (np.asarray(axis, float), lim)
        table[f"right_{j}.{d}"] = (np.asarray(mirror_axis(axis), float), lim)
    return table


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
