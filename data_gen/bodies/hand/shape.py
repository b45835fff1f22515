"""The hand's shape space: six measurements and how they deform its template.

Shape sampling (`sample_shape`): each parameter mean + sd * z, z ~ N(0, 1) truncated to
[-2.5, 2.5]: hand length m 0.19 +- 0.01 (0.165 .. 0.215, wrist joint to middle fingertip,
exact); palm width, palm thickness, finger length, finger girth, thumb length: factors.
A shape scales the palm and each digit along and across itself (`data_gen.shapes.scale_bones`),
then the whole hand about the wrist to its length.

Dimensions: N vertices, J = 16 joints.
"""
from __future__ import annotations

import numpy as np

from ...shapes import along, scale_bones, shape_space
from ...skeleton import Skeleton
from ...template import Template
from .template import CHAINS, J

#: (mean, sd) of each parameter; z is truncated to +-TRUNCATION sd.
DISTRIBUTION = {
    "hand_length": (0.19, 0.01),
    "palm_width": (1.0, 0.06),
    "palm_thickness": (1.0, 0.08),
    "finger_length": (1.0, 0.06),
    "finger_girth": (1.0, 0.08),
    "thumb_length": (1.0, 0.06),
}
#: The largest bounding-box side of any hand, metres, at rest or posed (hi = 10 lo).
SCALE = (0.05, 0.5)
HandShape = shape_space(
    "HandShape", DISTRIBUTION, size="hand_length", module=__name__,
    doc="Hand measurements: hand_length in metres (wrist joint to middle fingertip), the rest factors; "
        "the defaults are the mean hand.")
#: Every body's shape class under one name (data_gen.domains).
Shape = HandShape
#: sample_shape(rng) -> HandShape: one shape from the documented distribution (module docstring).
sample_shape = HandShape.sample


def _bone_scales(skeleton: Skeleton, shape: HandShape) -> np.ndarray:
    """Per-joint scale matrices (J, 3, 3) acting on offsets from that joint, in rest axes."""
    rest = skeleton.rest_joints
    scales = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))
    scales[J["wrist"]] = np.diag([shape.palm_width, 1.0, shape.palm_thickness])
    for f, names in CHAINS.items():  # along the digit (length) and across it (girth)
        a = rest[J[f"{f}_{names[1]}"]] - rest[J[f"{f}_{names[0]}"]]  # digits are straight at rest
        length = shape.thumb_length if f == "thumb" else shape.finger_length
        for n in names:
            scales[J[f"{f}_{n}"]] = along(a, length, shape.finger_girth)
    return scales


def shaped_rest(template: Template, shape: HandShape) -> tuple[np.ndarray, Skeleton]:
    """The shaped rest mesh (N, 3) float64 metres, wrist at the origin, and its Skeleton (J, 3)."""
    sk = template.skeleton
    verts, joints = scale_bones(template, _bone_scales(sk, shape))
    # Then scale the whole hand about the wrist to the sampled length (to the highest tip).
    wrist = joints[J["wrist"]]
    k = shape.hand_length / (verts[:, 1].max() - wrist[1])
    return wrist + (verts - wrist) * k, Skeleton(sk.names, sk.parents, wrist + (joints - wrist) * k)
