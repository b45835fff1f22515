"""The shape space: eleven body measurements and how they deform a template.

A shape is applied like SMPL's shape blend shapes, but driven by the skeleton: each
vertex follows its skinning weights, and each bone scales its part along the bone
(length) and across it (girth), carried by re-solved rest joints. Because the deformation
is a function of rest position and weights only, it acts the same at every resolution.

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

from .skeleton import JOINT_INDEX as J
from .skeleton import Skeleton
from .template import Template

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
#: Every domain's shape space is truncated here (z in +-2.5 sd), so its bodies stay plausible.
TRUNCATION = 2.5


@dataclass(frozen=True)
class Shape:
    """Body measurements: height in metres, belly bulge in metres, the rest are factors."""

    height: float = 1.72
    leg_length: float = 1.0
    arm_length: float = 1.0
    torso_length: float = 1.0
    shoulder_width: float = 1.0
    hip_width: float = 1.0
    arm_girth: float = 1.0
    leg_girth: float = 1.0
    torso_girth: float = 1.0
    head_size: float = 1.0
    belly: float = 0.02

    def to_array(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in fields(self)])

    @property
    def root_scale(self) -> float:
        """Stature relative to the mean body: a motion's root translation (a bob, a jump) scales with it."""
        return self.height / DISTRIBUTION["height"][0]

    def to_dict(self) -> dict:
        return asdict(self)


def truncated_normal(rng: np.random.Generator, distribution: dict, truncation: float = TRUNCATION) -> dict:
    """{name: mean + sd * z} for each (mean, sd) of `distribution`, z ~ N(0, 1) truncated to +-truncation."""
    values = {}
    for name, (mean, sd) in distribution.items():
        z = rng.standard_normal()
        while abs(z) > truncation:  # rejection keeps the truncated normal exact
            z = rng.standard_normal()
        values[name] = mean + sd * z
    return values


def sample_shape(rng: np.random.Generator) -> Shape:
    """One shape from the documented distribution (module docstring)."""
    values = truncated_normal(rng, DISTRIBUTION)
    values["belly"] = max(values["belly"], 0.0)
    return Shape(**values)


def _bone_scales(skeleton: Skeleton, shape: Shape) -> np.ndarray:
    """Per-joint scale matrices (J, 3, 3) acting on offsets from that joint, in rest axes."""
    rest = skeleton.rest_joints
    scales = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))

    def along(j, a, length, girth):
        """Scale by `length` along direction a and by `girth` across it."""
        a = a / np.linalg.norm(a)
        scales[j] = length * np.outer(a, a) + girth * (np.eye(3) - np.outer(a, a))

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
        along(J[c], bone(c, sh), s.shoulder_width, 1.0)
        along(J[sh], bone(sh, el), s.arm_length, s.arm_girth)
        along(J[el], bone(el, wr), s.arm_length, s.arm_girth)
        along(J[wr], bone(el, wr), s.arm_length, 1.0)  # the hand continues the forearm
        along(J[side + "hip"], bone(side + "hip", side + "knee"), s.leg_length, s.leg_girth)
        along(J[side + "knee"], bone(side + "knee", side + "ankle"), s.leg_length, s.leg_girth)
    return scales


def scale_bones(template: Template, scales: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply per-joint scale matrices (J, 3, 3) to a template's rest mesh (any domain).

    Returns:
        vertices (N, 3) and rest joints (J, 3), metres: the joints re-solved down the tree,
        and v' = sum_j w_j (J'_j + S_j (v - J_j)), so each bone carries and scales its part.
    """
    sk = template.skeleton
    rest = sk.rest_joints
    joints = np.empty_like(rest)
    for i, p in enumerate(sk.parents):  # re-solve the rest joints down the tree
        joints[i] = rest[i] if p < 0 else joints[p] + scales[p] @ (rest[i] - rest[p])
    # sum_j w_j (J'_j + S_j (v - J_j)) = W J' + (sum_j w_j S_j) v - W (S_j J_j): three
    # matrix products over the joints instead of an (N, J, 3) tensor per call.
    W = template.weights                                                    # (N, J)
    blended = (W @ scales.reshape(len(rest), 9)).reshape(-1, 3, 3)          # (N, 3, 3)
    moved = (scales @ rest[:, :, None])[..., 0]                             # (J, 3): S_j J_j
    own = (blended @ template.vertices[:, :, None])[..., 0]                 # (N, 3)
    return W @ joints + own - W @ moved, joints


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
