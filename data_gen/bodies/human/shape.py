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

from dataclasses import asdict, dataclass, fields

import numpy as np

from ...shapes import TRUNCATION, along, outside_truncation, scale_bones, truncated_normal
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
_MEAN = {name: mean for name, (mean, _) in DISTRIBUTION.items()}


@dataclass(frozen=True)
class Shape:
    """Body measurements: height in metres, belly bulge in metres, the rest are factors (defaults: the mean body)."""

    height: float = _MEAN["height"]
    leg_length: float = _MEAN["leg_length"]
    arm_length: float = _MEAN["arm_length"]
    torso_length: float = _MEAN["torso_length"]
    shoulder_width: float = _MEAN["shoulder_width"]
    hip_width: float = _MEAN["hip_width"]
    arm_girth: float = _MEAN["arm_girth"]
    leg_girth: float = _MEAN["leg_girth"]
    torso_girth: float = _MEAN["torso_girth"]
    head_size: float = _MEAN["head_size"]
    belly: float = _MEAN["belly"]

    def to_array(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in fields(self)])

    @property
    def root_scale(self) -> float:
        """Stature relative to the mean body: a motion's root translation (a bob, a jump) scales with it."""
        return self.height / DISTRIBUTION["height"][0]

    def to_dict(self) -> dict:
        return asdict(self)


def sample_shape(rng: np.random.Generator) -> Shape:
    """One shape from the documented distribution (module docstring)."""
    values = truncated_normal(rng, DISTRIBUTION, TRUNCATION)
    values["belly"] = max(values["belly"], 0.0)
    return Shape(**values)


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
    """The template's rest mesh and skeleton with a shape applied.

    Returns:
        vertices: float array of shape (N, 3), metres, feet on y = 0.
        skeleton: the same joint tree with the shape's rest joints (J, 3).
    """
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


def out_of_range_shape(rng: np.random.Generator, z_range: tuple[float, float]) -> Shape:
    """A shape with every parameter at mean +- sd * |z|, |z| ~ U(z_range), random sign (the belly clipped to >= 0).

    With z_range beyond TRUNCATION: a body outside the training distribution (data_gen.variants).
    """
    values = outside_truncation(rng, DISTRIBUTION, z_range)
    values["belly"] = max(values["belly"], 0.0)  # a negative bulge is not a body
    return Shape(**values)
