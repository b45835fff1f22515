"""The human: SMPL's 22-joint body, its shape space of eleven measurements and 13 motion families.

`template` builds the closed mesh at a resolution ("small", "smpl", "detailed"), `shape`
samples and applies body measurements, `motions` holds the DOFs, the families and their
seen / unseen split. Every name `data_gen.domains` reads is here, as in every body package;
`data_gen`'s top level re-exports the human's as the package default.
"""
from ...shapes import TRUNCATION
from .motions import (DOFS, FAMILIES, SEEN_FAMILIES, UNSEEN_FAMILIES, Motion, dofs_to_rotations, pose,
                      sample_motion)
from .shape import DISTRIBUTION, SCALE, Shape, out_of_range_shape, sample_shape, shaped_rest
from .template import (EXTREMITIES, JOINT_INDEX, JOINT_NAMES, NAME, PARENTS, RESOLUTIONS, extremity_mask, humanoid,
                       primitives, rest_skeleton, template)

#: Left-right symmetric: a mirrored body and motion (x -> -x) are this domain's too (its DOFs are
#: `dofs.mirrored_dofs`), which `lart_mini.pipeline.mirror` relies on.
MIRROR_SYMMETRIC = True

__all__ = [
    "MIRROR_SYMMETRIC",
    "TRUNCATION", "DOFS", "FAMILIES", "SEEN_FAMILIES", "UNSEEN_FAMILIES", "Motion", "dofs_to_rotations", "pose",
    "sample_motion", "DISTRIBUTION", "SCALE", "Shape", "out_of_range_shape", "sample_shape", "shaped_rest",
    "EXTREMITIES", "JOINT_INDEX", "JOINT_NAMES", "NAME", "PARENTS", "RESOLUTIONS", "extremity_mask", "humanoid",
    "primitives", "rest_skeleton", "template",
]
