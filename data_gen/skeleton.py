"""Joint trees, forward kinematics and linear blend skinning (LBS), for any body.

Conventions, shared by every template (SMPL's and glTF's): metres, Y up, the body
faces +Z, the subject's left is +X. Every joint's rest frame is aligned with the world
axes (as in SMPL), so a joint rotation is expressed directly in world axes at rest.
Each body's joint names and parents are its own (`data_gen.bodies.<name>.template`).

Dimensions: T frames, J joints, N vertices.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Skeleton:
    """A joint tree with rest positions.

    Attributes:
        names: J joint names.
        parents: J parent indices, -1 for the root; a parent always precedes its child.
        rest_joints: float array of shape (J, 3), rest positions in metres.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    rest_joints: np.ndarray

    def __post_init__(self):
        if len(self.names) != len(self.parents) or self.rest_joints.shape != (len(self.names), 3):
            raise ValueError(
                f"Skeleton: {len(self.names)} names, {len(self.parents)} parents and "
                f"rest_joints of shape {self.rest_joints.shape} do not agree"
            )
        if any(p >= i for i, p in enumerate(self.parents)):
            raise ValueError("Skeleton: every parent must come before its child")

    @property
    def num_joints(self) -> int:
        return len(self.names)


def forward_kinematics(
    skeleton: Skeleton, rotations: np.ndarray, root_translation: np.ndarray | None = None
) -> np.ndarray:
    """World transforms of every joint for a whole sequence.

    Args:
        skeleton: the joint tree and its rest joints, (J, 3) metres.
        rotations: float array of shape (T, J, 3, 3), each joint's rotation in its rest frame.
        root_translation: optional float array of shape (T, 3), metres, added to the root.

    Returns:
        float array of shape (T, J, 4, 4): the skinning transforms G_j that map a rest-pose
        point to its posed position when fully bound to joint j (rest offset removed, as in
        SMPL).
    """
    rotations = np.asarray(rotations, dtype=np.float64)
    t, j = rotations.shape[:2]
    if rotations.shape[2:] != (3, 3) or j != skeleton.num_joints:
        raise ValueError(
            f"rotations must have shape (T, {skeleton.num_joints}, 3, 3), got {rotations.shape}"
        )
    rest = skeleton.rest_joints.astype(np.float64)
    world_r = np.empty((t, j, 3, 3))
    world_p = np.empty((t, j, 3))
    for i, parent in enumerate(skeleton.parents):  # the tree walk is sequential by nature
        if parent < 0:
            world_r[:, i] = rotations[:, i]
            world_p[:, i] = rest[i]
            if root_translation is not None:
                world_p[:, i] += root_translation
        else:
            world_r[:, i] = world_r[:, parent] @ rotations[:, i]
            offset = rest[i] - rest[parent]
            world_p[:, i] = world_p[:, parent] + world_r[:, parent] @ offset
    g = np.zeros((t, j, 4, 4))
    g[..., :3, :3] = world_r
    # Remove the rest position so that G_j @ [v_rest, 1] is the posed point.
    g[..., :3, 3] = world_p - np.einsum("tjab,jb->tja", world_r, rest)
    g[..., 3, 3] = 1.0
    return g


def posed_joints(transforms: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Posed joint positions (T, J, 3) from skinning transforms (T, J, 4, 4)."""
    rest = skeleton.rest_joints
    return np.einsum("tjab,jb->tja", transforms[..., :3, :3], rest) + transforms[..., :3, 3]


def linear_blend_skinning(
    vertices: np.ndarray, weights: np.ndarray, transforms: np.ndarray
) -> np.ndarray:
    """Pose a rest mesh for a whole sequence at once.

    Args:
        vertices: float array of shape (N, 3), rest pose, metres.
        weights: float array of shape (N, J), rows summing to 1.
        transforms: float array of shape (T, J, 4, 4) from `forward_kinematics`.

    Returns:
        float array of shape (T, N, 3), metres.
    """
    # Blend the transforms first (T, N, 3, 4): one (N, J) x (J, T * 12) matrix product
    # (BLAS) instead of a loop per vertex and joint, then one 3x3 product per vertex.
    T, J = transforms.shape[:2]
    rows = np.moveaxis(transforms[:, :, :3, :], 1, 0).reshape(J, T * 12)  # (J, T*12)
    blended = np.moveaxis((weights @ rows).reshape(-1, T, 3, 4), 1, 0)  # (T, N, 3, 4)
    return (blended[..., :3] @ vertices[:, :, None])[..., 0] + blended[..., 3]
