"""The human's shape space: eleven body measurements and how they deform its template.

A shape is applied by `data_gen.shapes.scale_bones` (each bone scales its part along and
across itself), then a belly bulge, then the whole body is scaled to its height.

Sampling distribution (documented contract, `sample_shape`): every parameter is drawn
independently as mean + sd * z with z ~ N(0, 1) truncated to [-2.5, 2.5]:

    height m 1.72 +- 0.08 (1.52 .. 1.92)   leg/arm/torso length x 1 +- 0.05
    shoulder/hip width x 1 +- 0.06        arm/leg/torso girth x 1 +- 0.1
    head size x 1 +- 0.04                 belly m 0.02 +- 0.016, clipped to >= 0

Dimensions: N vertices, J joints.
"""
from __future__ import annotations

import numpy as np

from ...shapes import along, scale_bones, shape_space
from ...skeleton import Skeleton
from ...template import Template
from .template import J

#: (mean, sd) of each parameter; z is truncated to +-TRUNCATION sd.
DISTRIBUTION = {
    "height": (1.72, 0.08),
    "leg_length": (1.0, 0.05),
    "arm_length": (1.0, 0.05),
    "torso_length": (1.0, 0.05),
    "shoulder_width": (1.0, 0.06),
    "hip_width": (1.0, 0.06),
    "arm_girth": (1.0, 0.1),
    "leg_girth": (1.0, 0.1),
    "torso_girth": (1.0, 0.1),
    "head_size": (1.0, 0.04),
    "belly": (0.02, 0.016),
}
#: The largest bounding-box side of any body, metres, at rest or posed (hi = 10 lo).
SCALE = (0.3, 3.0)
# A negative belly bulge is not a body: sampled shapes clip it to 0.
Shape = shape_space("Shape", DISTRIBUTION, size="height", floors={"belly": 0.0}, module=__name__,
                    doc="Body measurements: height in metres, belly bulge in metres, the rest are factors "
                        "(defaults: the mean body).")
#: sample_shape(rng) -> Shape: one shape from the documented distribution (module docstring).
sample_shape = Shape.sample
#: out_of_range_shape(rng, z_range) -> Shape: every parameter at mean +- sd * |z|, |z| ~ U(z_range), random
#: sign, the belly clipped as in sampling; beyond TRUNCATION, a body outside training (data_gen.variants).
out_of_range_shape = Shape.out_of_range


def _bone_scales(skeleton: Skeleton, shape: Shape) -> np.ndarray:
    """Per-joint scale matrices (J, 3, 3) acting on offsets from that joint, in rest axes."""
    rest = skeleton.rest_joints
    scales = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))

    def bone(j, child):
        return rest[J[child]] - rest[J[j]]

    s = shape
    # Thick thighs widen the hips too, so they never overlap at the groin.
    scales[J["pelvis"]] = np.diag([s.hip_width * max(s.torso_girth, s.leg_girth), s.torso_length, s.torso_girth])
    for name in ("spine1", "spine2", "spine3"):
        scales[J[name]] = np.diag([s.torso_girth, s.torso_length, s.torso_girth])
    scales[J["neck"]] = np.diag([1.0, s.torso_length, 1.0])
    scales[J["head"]] = s.head_size * np.eye(3)
    for side in ("left_", "right_"):
        c, sh, el, wr = (side + n for n in ("collar", "shoulder", "elbow", "wrist"))
        scales[J[c]] = along(bone(c, sh), s.shoulder_width, 1.0)
        scales[J[sh]] = along(bone(sh, el), s.arm_length, s.arm_girth)
        scales[J[el]] = along(bone(el, wr), s.arm_length, s.arm_girth)
        scales[J[wr]] = along(bone(el, wr), s.arm_length, 1.0)  # the hand continues the forearm
        scales[J[side + "hip"]] = along(bone(side + "hip", side + "knee"), s.leg_length, s.leg_girth)
        scales[J[side + "knee"]] = along(bone(side + "knee", side + "ankle"), s.leg_length, s.leg_girth)
    return scales


def shaped_rest(template: Template, shape: Shape) -> tuple[np.ndarray, Skeleton]:
    """The shaped rest mesh (N, 3) float metres, feet on y = 0, and its Skeleton of shaped rest joints (J, 3)."""
    sk = template.skeleton
    verts, joints = scale_bones(template, _bone_scales(sk, shape))
    # Belly: a forward bulge over the abdomen, fading to nothing at the sides and back.
    navel = joints[J["spine1"]]
    rel = verts - navel
    bump = np.exp(-(rel[:, 1] / 0.11) ** 2 - (rel[:, 0] / (0.12 * shape.torso_girth)) ** 2)
    front = np.clip(rel[:, 2] / (0.08 * shape.torso_girth), 0.0, 1.0)
    verts = verts + np.outer(shape.belly * bump * front, [0.0, 0.0, 1.0])
    # Finally scale the whole body to the sampled stature, feet on the ground.
    floor = verts[:, 1].min()
    k = shape.height / (verts[:, 1].max() - floor)
    ground = np.array([0.0, floor, 0.0])
    verts = (verts - ground) * k
    joints = (joints - ground) * k
    return verts, Skeleton(sk.names, sk.parents, joints)
