"""Posing: a template with a shape, driven by a motion, as a (T, N, 3) sequence.

Dimensions: T frames, N vertices, J joints.
"""
from __future__ import annotations

import numpy as np

from .motions import Motion
from .shapes import Shape, shaped_rest
from .skeleton import forward_kinematics, linear_blend_skinning, posed_joints
from .template import Template


def pose(template: Template, shape: Shape, motion: Motion | None, times=None,
         rotations: np.ndarray | None = None, with_joints: bool = False):
    """Pose a template for a whole sequence at once (vectorised LBS).

    Args:
        template: the rest mesh, skeleton and weights.
        shape: body measurements (`shapes.Shape`).
        motion: a sampled `motions.Motion`, evaluated at `times` (T,) seconds; or None
            with explicit `rotations` (T, J, 3, 3) and no root translation.
        with_joints: also return the posed joints.

    Returns:
        vertices, float64 array of shape (T, N, 3), metres; and joints (T, J, 3) if asked.
    """
    rest_vertices, skeleton = shaped_rest(template, shape)
    if motion is not None:
        times = np.atleast_1d(np.asarray(times, dtype=np.float64))
        rotations = motion.rotations(times)
        root = motion.root_translation(times) * (shape.height / 1.72)  # bob scales with stature
    elif rotations is None:
        raise ValueError("pose: give a motion and times, or rotations of shape (T, J, 3, 3)")
    else:
        root = None
    g = forward_kinematics(skeleton, rotations, root)
    verts = linear_blend_skinning(rest_vertices, template.weights, g)
    return (verts, posed_joints(g, skeleton)) if with_joints else verts
