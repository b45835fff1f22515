"""Posing, for any body: a shaped template driven by a motion, as a (T, N, 3) sequence.

Every body poses the same way: its shape's rest mesh and skeleton (the body's
`shaped_rest`), forward kinematics, linear blend skinning; only the shape space differs,
so each body's `pose` is `posing(its shaped_rest)`.

Dimensions: T frames, N vertices, J joints.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .motions import Motion
from .skeleton import forward_kinematics, linear_blend_skinning, posed_joints
from .template import Template


def animate(template: Template, rest_vertices: np.ndarray, skeleton, motion: Motion | None, times=None,
            root_scale: float = 1.0, rotations: np.ndarray | None = None, with_joints: bool = False):
    """A shaped rest mesh driven by a motion, for any body (vectorised LBS).

    Args:
        template: supplies the skinning weights. rest_vertices: (N, 3) and skeleton: the
            shaped rest body (the body's `shaped_rest`).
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


def posing(shaped_rest: Callable) -> Callable:
    """The `pose` function of a body whose shapes `shaped_rest(template, shape) -> (vertices, skeleton)` applies."""

    def pose(template: Template, shape, motion: Motion | None, times=None, rotations: np.ndarray | None = None,
             with_joints: bool = False):
        """Pose a template with a shape for a whole sequence at once.

        Args:
            template: the body's rest mesh, skeleton and weights.
            shape: the body's measurements (its Shape); its `root_scale` scales the root motion.
            motion: a sampled Motion of the body, evaluated at `times` (T,) seconds; or None
                with explicit `rotations` (T, J, 3, 3) and no root translation.
            with_joints: also return the posed joints.

        Returns:
            vertices, float64 array of shape (T, N, 3), metres; and joints (T, J, 3) if asked.
        """
        return animate(template, *shaped_rest(template, shape), motion, times, shape.root_scale, rotations,
                       with_joints)

    return pose
