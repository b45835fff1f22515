"""The hand: a right hand with MANO's 16 joints, its shape space of six measurements and 8 motion families.

`template` builds the closed mesh ("small", 1,200 vertices), `shape` samples and applies
hand measurements, `motions` holds the DOFs, the families (fist, point, grasp, spread, wave,
count, pinch, tap) and their seen / unseen split. Every name `data_gen.domains` reads is
here, as in every body package.
"""
from ...shapes import TRUNCATION
from .motions import (DOFS, FAMILIES, SEEN_FAMILIES, UNSEEN_FAMILIES, Motion, dofs_to_rotations, pose,
                      sample_motion)
from .shape import DISTRIBUTION, SCALE, HandShape, Shape, sample_shape, shaped_rest
from .template import (BUILD_SCALE, CHAINS, FINGERS, JOINT_INDEX, JOINT_NAMES, NAME, PARENTS, RESOLUTIONS,
                       primitives, rest_skeleton, template)

__all__ = [
    "TRUNCATION", "DOFS", "FAMILIES", "SEEN_FAMILIES", "UNSEEN_FAMILIES", "Motion", "dofs_to_rotations", "pose",
    "sample_motion", "DISTRIBUTION", "SCALE", "HandShape", "Shape", "sample_shape", "shaped_rest", "BUILD_SCALE",
    "CHAINS", "FINGERS", "JOINT_INDEX", "JOINT_NAMES", "NAME", "PARENTS", "RESOLUTIONS", "primitives",
    "rest_skeleton", "template",
]
