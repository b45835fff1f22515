"""Posing: a template with a shape, driven by a motion, as a (T, N, 3) sequence.

Dimensions: T frames, N vertices, J joints.
"""
from __future__ import annotations

import numpy as np

from .motions import Motion
from .shapes import Shape, shaped_rest
from .skeleton import forward_kinematics, linear_blend_skinning, posed_joints
from .template import Template


def animate(template: Template, rest_vertices: np.ndarray, skeleton, motion: Motion | None, times=None,
            root_scale: float = 1.0, rotations: np.ndarray | None = None, with_joints: bool = False):
    """A shaped rest mesh driven by a motion, for any domain (vectorised LBS).

    Args:
        template: supplies the skinning weights. rest_vertices: (N, 3) and skeleton: the
            shaped rest body (the domain's `shaped_rest`).
        motion: a sampled Motion evaluated at `times` (T,) seconds; or None with explicit
            `rotations` (T, J, 3, 3) and no root translation.
        root_scale: the body's size relative to the mean body a motion's root translation
            was written for (a taller body jumps higher); each shape's `root_scale`.
        with_joints: also return the posed joints.

    Returns:
        vertices, float64 array of shape (T, N, 3), metres; and joints (T, J, 3) if asked.
    """
    if motion is not None:
        times = np.atleast_1d(np.asarray(times, dtype=np.float64))
        rotations = motion.rotations(times)
        root = motion.root_translation(times) * root_scale
    elif rotations is None:
        raise ValueError("pose: give a motion and times, or rotations of shape (T, J, 3, 3)")
    else:
        root = None
    g = forward_kinematics(skeleton, rotations, root)
    verts = linear_blend_skinning(rest_vertices, template.weights, g)
    return (verts, posed_joints(g, skeleton)) if with_joints else verts


def pose(template: Template, shape: Shape, motion: Motion | None, times=None,
         rotations: np.ndarray | None = None, with_joints: bool = False):
    """Pose the human template for a whole sequence at once (`animate` with the human's shapes).

    Args:
        template: the rest mesh, skeleton and weights.
        shape: body measurements (`shapes.Shape`).
        motion: a sampled `motions.Motion`, evaluated at `times` (T,) seconds; or None
            with explicit `rotations` (T, J, 3, 3) and no root translation.
        with_joints: also return the posed joints.

    Returns:
        vertices, float64 array of shape (T, N, 3), metres; and joints (T, J, 3) if asked.
    """
    return animate(template, *shaped_rest(template, shape), motion, times, shape.root_scale, rotations, with_joints)
