"""The quadruped's shape space: eight measurements and how they deform its template.

Each parameter is mean + sd * z, z ~ N(0, 1) truncated to [-2.5, 2.5] (`sample_shape`):

    withers height m 0.65 +- 0.12 (0.35 .. 0.95)   body length x 1 +- 0.06
    leg length x 1 +- 0.08     girth x 1 +- 0.07     leg girth x 1 +- 0.08
    neck length x 1 +- 0.1     head size x 1 +- 0.06  tail length x 1 +- 0.12

A shape scales each bone along and across itself (`data_gen.shapes.scale_bones`), then the
whole animal to its withers height, paws on the floor.

Dimensions: N vertices, J = 25 joints.
"""
from __future__ import annotations

import numpy as np

from ...shapes import BodyShape, along, scale_bones, shape_space
from ...skeleton import Skeleton
from ...template import Template
from .template import LEGS, MEAN_WITHERS, SEGMENTS, TAIL_TIP, WITHERS_TOP, J

#: (mean, sd) of each parameter; z is truncated to +-TRUNCATION sd.
DISTRIBUTION = {
    "withers_height": (MEAN_WITHERS, 0.12), "body_length": (1.0, 0.06), "leg_length": (1.0, 0.08),
    "girth": (1.0, 0.07), "leg_girth": (1.0, 0.08), "neck_length": (1.0, 0.1),
    "head_size": (1.0, 0.06), "tail_length": (1.0, 0.12),
}
#: Largest bounding-box side (m) of every shape, at rest and posed: a factor of exactly 10.
SCALE = (0.3, 3.0)
QuadrupedShape = shape_space(
    "QuadrupedShape", DISTRIBUTION, size="withers_height", module=__name__,
    doc="Body measurements: withers height in metres, the rest are factors of the mean animal (the defaults).",
    namespace={"size": BodyShape.root_scale})  # the quadruped's own, older name for root_scale
#: Every body's shape class under one name (data_gen.domains).
Shape = QuadrupedShape
#: sample_shape(rng) -> QuadrupedShape: one shape from the documented distribution (module docstring).
sample_shape = QuadrupedShape.sample


def _bone_scales(skeleton: Skeleton, s: QuadrupedShape) -> np.ndarray:
    """Per-joint scale matrices (J, 3, 3) acting on offsets from that joint, in rest axes."""
    rest = skeleton.rest_joints
    scales = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))

    # The trunk runs along Z: its length along Z, its girth across (this also spreads the
    # shoulders and hips with the body, so thick legs never meet).
    for j in ("pelvis", "spine", "chest"):
        scales[J[j]] = np.diag([s.girth, s.girth, s.body_length])
    for j, child in (("neck1", "neck2"), ("neck2", "head"), ("tail1", "tail2"), ("tail2", "tail3")):
        scales[J[j]] = along(rest[J[child]] - rest[J[j]], s.neck_length if j.startswith("neck") else s.tail_length,
                             s.girth if j.startswith("neck") else 1.0)
    scales[J["tail3"]] = along(TAIL_TIP, s.tail_length, 1.0)
    scales[J["head"]] = s.head_size * np.eye(3)
    for side in ("left_", "right_"):
        for leg in LEGS:
            chain = [side + n for n in SEGMENTS[leg]]
            for j, child in zip(chain[:-1], chain[1:]):
                scales[J[j]] = along(rest[J[child]] - rest[J[j]], s.leg_length, s.leg_girth)
            scales[J[chain[-1]]] = s.leg_girth * np.eye(3)  # the paw
    return scales


def shaped_rest(template: Template, shape: QuadrupedShape) -> tuple[np.ndarray, Skeleton]:
    """The shaped rest mesh (N, 3) float64 metres, paws on y = 0, and its Skeleton of shaped rest joints (J, 3)."""
    sk = template.skeleton
    verts, joints = scale_bones(template, _bone_scales(sk, shape))
    # Scale the whole animal to its withers height (top of the ribcage), paws on the floor.
    floor = verts[:, 1].min()
    withers = joints[J["chest"], 1] + shape.girth * WITHERS_TOP
    k = shape.withers_height / (withers - floor)
    ground = np.array([0.0, floor, 0.0])
    return (verts - ground) * k, Skeleton(sk.names, sk.parents, (joints - ground) * k)
