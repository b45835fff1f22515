"""The quadruped: a 25-joint four-legged body (a small dog to a pony), eight measurements and 6 motion families.

`template` builds the closed mesh ("small", 1,200 vertices), `shape` samples and applies
body measurements, `motions` holds the DOFs, the gaits and movements (walk, trot, gallop,
sit, head turn, tail wag) and their seen / unseen split. Every name `data_gen.domains`
reads is here, as in every body package.
"""
from ...shapes import TRUNCATION
from .motions import (DOFS, FAMILIES, SEEN_FAMILIES, UNSEEN_FAMILIES, Motion, dofs_to_rotations, pose,
                      sample_motion)
from .shape import DISTRIBUTION, SCALE, QuadrupedShape, Shape, sample_shape, shaped_rest
from .template import (JOINT_INDEX, JOINT_NAMES, MEAN_WITHERS, NAME, PARENTS, RESOLUTIONS, primitives,
                       rest_skeleton, template)

#: Left-right symmetric: a mirrored body and motion (x -> -x) are this domain's too (its DOFs are
#: `dofs.mirrored_dofs`), which `lart_mini.pipeline.mirror` relies on.
MIRROR_SYMMETRIC = True

__all__ = [
    "MIRROR_SYMMETRIC",
    "TRUNCATION", "DOFS", "FAMILIES", "SEEN_FAMILIES", "UNSEEN_FAMILIES", "Motion", "dofs_to_rotations", "pose",
    "sample_motion", "DISTRIBUTION", "SCALE", "QuadrupedShape", "Shape", "sample_shape", "shaped_rest",
    "JOINT_INDEX", "JOINT_NAMES", "MEAN_WITHERS", "NAME", "PARENTS", "RESOLUTIONS", "primitives", "rest_skeleton",
    "template",
]
