"""A procedural quadruped: skeleton, closed template, shape space, DOFs, gaits and posing.

The humanoid's pipeline (`humanoid`, `shapes`, `dofs`, `motions`, `pose`) for a four-legged
body, from a small dog to a pony with horse-like proportions. The mean animal is a large dog,
0.65 m at the withers, standing square with its legs straight down. Conventions as
everywhere: metres, Y up, head towards +Z, the animal's left is +X, paws on y = 0 at rest,
every joint's rest frame aligned with the world axes.

Shape space (`sample_shape`): each parameter is mean + sd * z, z ~ N(0, 1) truncated to
[-2.5, 2.5]:

    withers height m 0.65 +- 0.12 (0.35 .. 0.95)   body length x 1 +- 0.06
    leg length x 1 +- 0.08     girth x 1 +- 0.07     leg girth x 1 +- 0.08
    neck length x 1 +- 0.1     head size x 1 +- 0.06  tail length x 1 +- 0.12

Dimensions: T frames, N vertices, J = 25 joints.
"""
from __future__ import annotations

import functools
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from . import motions
from .dofs import _mirror_axis, compose_rotations
from .sdf import Ellipsoid, RoundCone
from .shapes import TRUNCATION, scale_bones, truncated_normal
from .skeleton import Skeleton
from .pose import animate
from .template import Resolution, Template, build_template

NAME = "quadruped"
_LEGS = ("front", "hind")
_SEGMENTS = {"front": ("shoulder", "elbow", "wrist", "front_paw"), "hind": ("hip", "knee", "hock", "hind_paw")}
JOINT_NAMES = ("pelvis", "spine", "chest", "neck1", "neck2", "head", "tail1", "tail2", "tail3") + tuple(
    f"{side}_{seg}" for leg in _LEGS for side in ("left", "right") for seg in _SEGMENTS[leg])
_J = {name: i for i, name in enumerate(JOINT_NAMES)}
#: Spine, neck and head chained from the pelvis, the tail too; each leg a chain of four from
#: the chest (front) or the pelvis (hind).
PARENTS = (-1, 0, 1, 2, 3, 4, 0, 6, 7, 2, 9, 10, 11, 2, 13, 14, 15, 0, 17, 18, 19, 0, 21, 22, 23)

#: Vertex count and grid spacing (m); few diffusion steps, as 1,200 vertices give long edges.
RESOLUTIONS = {"small": Resolution(vertices=1200, spacing=0.008, skin_smoothing=8)}

#: Withers height of the mean animal (m). The joints and primitives below are drawn for a
#: 0.85 m animal and scaled to it by _DESIGN.
MEAN_WITHERS = 0.65
_DESIGN = MEAN_WITHERS / 0.85
# Left-side and midline rest joints (design m). Front and hind legs drop the same 0.53 m from
# shoulder/hip (same height) to paw, so every shape keeps four paws on the floor.
_MID = {"pelvis": (0, 0.70, -0.24), "spine": (0, 0.70, 0.0), "chest": (0, 0.70, 0.24),
        "neck1": (0, 0.82, 0.40), "neck2": (0, 0.93, 0.48), "head": (0, 1.03, 0.54),
        "tail1": (0, 0.80, -0.44), "tail2": (0, 0.74, -0.58), "tail3": (0, 0.65, -0.69)}
_LEFT = {"shoulder": (0.12, 0.58, 0.26), "elbow": (0.12, 0.38, 0.25), "wrist": (0.12, 0.18, 0.27),
         "front_paw": (0.12, 0.05, 0.28), "hip": (0.11, 0.58, -0.28), "knee": (0.11, 0.36, -0.24),
         "hock": (0.11, 0.2, -0.31), "hind_paw": (0.11, 0.05, -0.29)}
_TAIL_TIP = np.array([0.0, -0.11, -0.07])  # from tail3, the end of the last tail segment
_WITHERS_TOP = 0.15 * _DESIGN  # top of the chest ellipsoid above the chest joint (m): the withers


def rest_skeleton() -> Skeleton:
    """The mean animal's rest joints (J, 3), metres, paws on y = 0, facing +Z, left = +X."""
    joints = {n: np.asarray(p, float) for n, p in _MID.items()}
    for seg, p in _LEFT.items():
        joints["left_" + seg] = np.asarray(p, float)
        joints["right_" + seg] = np.asarray(p, float) * [-1, 1, 1]
    return Skeleton(JOINT_NAMES, PARENTS, _DESIGN * np.array([joints[n] for n in JOINT_NAMES]))


def primitives(skeleton: Skeleton) -> list:
    """The body's round cones and ellipsoids, each owned by the joint that moves it.

    Every part joins the tree at its parent only (legs 6 cm apart, ears 6 cm apart, tail
    behind the thighs), so the smooth union is one genus-0 surface.
    """
    r = dict(zip(skeleton.names, skeleton.rest_joints / _DESIGN))  # in design metres
    k = _DESIGN

    def cone(a, b, ra, rb, owner):
        return RoundCone(tuple(k * np.asarray(a)), tuple(k * np.asarray(b)), k * ra, k * rb, _J[owner])

    def ell(centre, radii, owner, rotation=np.eye(3)):
        return Ellipsoid(tuple(k * np.asarray(centre)), tuple(k * np.asarray(radii)), _J[owner], rotation)

    head = r["head"]
    prims = [
        ell(r["pelvis"] + [0, 0.0, -0.02], (0.135, 0.15, 0.27), "pelvis"),  # rump
        ell(r["spine"] + [0, -0.01, 0], (0.135, 0.15, 0.26), "spine"),      # barrel
        ell(r["chest"] + [0, -0.01, 0], (0.14, 0.16, 0.26), "chest"),       # ribcage
        cone(r["chest"] + [0, 0.06, 0.1], r["neck1"], 0.1, 0.085, "chest"),  # neck base
        cone(r["neck1"], r["neck2"], 0.085, 0.075, "neck1"),
        cone(r["neck2"], head, 0.075, 0.07, "neck2"),
        ell(head + [0, 0.02, 0.05], (0.09, 0.09, 0.11), "head"),            # cranium
        cone(head + [0, -0.01, 0.09], head + [0, -0.045, 0.26], 0.065, 0.04, "head"),  # muzzle
        cone(r["tail1"], r["tail2"], 0.038, 0.032, "tail1"),
        cone(r["tail2"], r["tail3"], 0.032, 0.026, "tail2"),
        cone(r["tail3"], r["tail3"] + _TAIL_TIP, 0.026, 0.02, "tail3"),
    ]
    for side, sign in (("left_", 1.0), ("right_", -1.0)):
        # flat ears, tilted 20 degrees outwards
        ear = Rotation.from_rotvec([0, 0, -0.35 * sign]).as_matrix()
        prims.append(ell(head + [0.055 * sign, 0.1, 0.01], (0.014, 0.05, 0.032), "head", ear))
        for leg, (r0, r1, r2) in (("front", (0.062, 0.045, 0.035)), ("hind", (0.08, 0.05, 0.035))):
            a, b, c, paw = (side + s for s in _SEGMENTS[leg])
            prims += [cone(r[a] + [0, 0.06, 0], r[b], r0, r1, a), cone(r[b], r[c], r1 - 0.005, r2, b),
                      cone(r[c], r[paw], r2 - 0.005, r2 - 0.005, c),
                      ell(r[paw] + [0, -0.015, 0.03], (0.04, 0.035, 0.055), paw)]  # sole on y = 0
    return prims


@functools.lru_cache(maxsize=None)  # the cache key's repr of every primitive costs ~9 ms a call
def template(resolution: str = "small") -> Template:
    """The quadruped template at a named resolution (built once, cached on disk)."""
    if resolution not in RESOLUTIONS:
        raise ValueError(f"resolution must be one of {sorted(RESOLUTIONS)}, got {resolution!r}")
    skeleton = rest_skeleton()
    return build_template(f"quadruped-{resolution}", skeleton, primitives(skeleton), RESOLUTIONS[resolution],
                          reference=None)


# ---- shape space ----------------------------------------------------------------------
#: (mean, sd) of each parameter; z is truncated to +-TRUNCATION sd.
DISTRIBUTION = {
    "withers_height": (MEAN_WITHERS, 0.12), "body_length": (1.0, 0.06), "leg_length": (1.0, 0.08),
    "girth": (1.0, 0.07), "leg_girth": (1.0, 0.08), "neck_length": (1.0, 0.1),
    "head_size": (1.0, 0.06), "tail_length": (1.0, 0.12),
}
#: Largest bounding-box side (m) of every shape, at rest and posed: a factor of exactly 10.
SCALE = (0.3, 3.0)


@dataclass(frozen=True)
class QuadrupedShape:
    """Body measurements: withers height in metres, the rest are factors of the mean animal."""

    withers_height: float = MEAN_WITHERS
    body_length: float = 1.0
    leg_length: float = 1.0
    girth: float = 1.0
    leg_girth: float = 1.0
    neck_length: float = 1.0
    head_size: float = 1.0
    tail_length: float = 1.0

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def size(self) -> float:
        """Overall scale relative to the mean animal (root motion scales with it)."""
        return self.withers_height / MEAN_WITHERS

    root_scale = size


def sample_shape(rng: np.random.Generator) -> QuadrupedShape:
    """One shape from the documented distribution (module docstring)."""
    return QuadrupedShape(**truncated_normal(rng, DISTRIBUTION, TRUNCATION))


def _bone_scales(skeleton: Skeleton, s: QuadrupedShape) -> np.ndarray:
    """Per-joint scale matrices (J, 3, 3) acting on offsets from that joint, in rest axes."""
    rest = skeleton.rest_joints
    scales = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))

    def along(j, direction, length, girth):
        a = direction / np.linalg.norm(direction)
        scales[_J[j]] = length * np.outer(a, a) + girth * (np.eye(3) - np.outer(a, a))

    # The trunk runs along Z: its length along Z, its girth across (this also spreads the
    # shoulders and hips with the body, so thick legs never meet).
    for j in ("pelvis", "spine", "chest"):
        scales[_J[j]] = np.diag([s.girth, s.girth, s.body_length])
    for j, child in (("neck1", "neck2"), ("neck2", "head"), ("tail1", "tail2"), ("tail2", "tail3")):
        along(j, rest[_J[child]] - rest[_J[j]], s.neck_length if j.startswith("neck") else s.tail_length,
              s.girth if j.startswith("neck") else 1.0)
    along("tail3", _TAIL_TIP, s.tail_length, 1.0)
    scales[_J["head"]] = s.head_size * np.eye(3)
    for side in ("left_", "right_"):
        for leg in _LEGS:
            chain = [side + n for n in _SEGMENTS[leg]]
            for j, child in zip(chain[:-1], chain[1:]):
                along(j, rest[_J[child]] - rest[_J[j]], s.leg_length, s.leg_girth)
            scales[_J[chain[-1]]] = s.leg_girth * np.eye(3)  # the paw
    return scales


def shaped_rest(template: Template, shape: QuadrupedShape) -> tuple[np.ndarray, Skeleton]:
    """The template's rest mesh and skeleton with a shape applied.

    Returns:
        vertices: float64 array of shape (N, 3), metres, paws on y = 0.
        skeleton: the same joint tree with the shape's rest joints (J, 3).
    """
    sk = template.skeleton
    verts, joints = scale_bones(template, _bone_scales(sk, shape))
    # Scale the whole animal to its withers height (top of the ribcage), paws on the floor.
    floor = verts[:, 1].min()
    withers = joints[_J["chest"], 1] + shape.girth * _WITHERS_TOP
    k = shape.withers_height / (withers - floor)
    ground = np.array([0.0, floor, 0.0])
    return (verts - ground) * k, Skeleton(sk.names, sk.parents, (joints - ground) * k)


# ---- degrees of freedom -------------------------------------------------------------------
_X, _Y, _Z, _NX, _NY, _NZ = (1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)
# (joint, dof) -> (axis for the LEFT side / the midline, (low, high) radians); a positive angle
# is what the name says on either side (right axes mirrored). About +X, a positive angle swings
# a downward bone back (-Z) and tips a forward bone down. A joint's last DOF (its main swing
# or flexion) acts last, on the already abducted or turned bone.
_MID_DOFS = {
    ("pelvis", "yaw"): (_Y, (-0.3, 0.3)), ("pelvis", "roll"): (_NZ, (-0.2, 0.2)),  # roll: top to the left
    ("pelvis", "pitch"): (_NX, (-0.3, 0.8)),                 # nose up: the rump goes down
    ("spine", "side"): (_Y, (-0.3, 0.3)), ("spine", "flex"): (_X, (-0.25, 0.35)),  # flex: back rounds
    ("chest", "side"): (_Y, (-0.3, 0.3)), ("chest", "flex"): (_X, (-0.25, 0.35)),
    ("neck1", "turn"): (_Y, (-0.6, 0.6)), ("neck1", "flex"): (_X, (-0.6, 0.9)),   # flex: head lowers
    ("neck2", "turn"): (_Y, (-0.6, 0.6)), ("neck2", "flex"): (_X, (-0.5, 0.7)),
    ("head", "tilt"): (_NZ, (-0.4, 0.4)), ("head", "turn"): (_Y, (-0.6, 0.6)), ("head", "flex"): (_X, (-0.5, 0.6)),
    **{(f"tail{i}", "wag"): (_NY, (-0.7, 0.7)) for i in (1, 2, 3)},              # wag: tip to the left
    **{(f"tail{i}", "lift"): (_X, (-0.4, 0.9)) for i in (1, 2, 3)},
}
_LEFT_DOFS = {
    ("shoulder", "abduct"): (_Z, (-0.2, 0.4)), ("shoulder", "swing"): (_NX, (-0.8, 0.9)),  # swing: paw forward
    ("elbow", "flex"): (_NX, (-0.1, 1.4)),        # the forearm swings forwards and up
    ("wrist", "flex"): (_X, (-0.2, 1.8)),         # the carpus folds the paw back
    ("front_paw", "flex"): (_X, (-0.5, 0.8)),     # toes down
    ("hip", "abduct"): (_Z, (-0.2, 0.4)), ("hip", "swing"): (_NX, (-0.7, 1.3)),
    ("knee", "flex"): (_X, (-0.1, 2.1)),          # the stifle folds the shin back
    ("hock", "flex"): (_NX, (-0.2, 1.9)),         # the hock folds the cannon forward
    ("hind_paw", "flex"): (_X, (-0.5, 0.8)),
}
#: "joint.dof" -> (unit axis in the joint's rest frame, (low, high) radians).
DOFS = {f"{j}.{d}": (np.asarray(axis, float), lim) for (j, d), (axis, lim) in _MID_DOFS.items()}
for (j, d), (axis, lim) in _LEFT_DOFS.items():
    DOFS[f"left_{j}.{d}"] = (np.asarray(axis, float), lim)
    DOFS[f"right_{j}.{d}"] = (np.asarray(_mirror_axis(axis), float), lim)


def dofs_to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
    """Joint rotations (T, J, 3, 3) from {"joint.dof": (T,) radians}, composed in `DOFS` order."""
    return compose_rotations(dofs, num_frames, DOFS, _J, len(JOINT_NAMES))


# ---- motion families --------------------------------------------------------------------
# Each takes times (T,) s and returns ({dof: (T,) radians}, root translation (T, 3) m).
# Animals move on the spot (a treadmill), like the humanoid's walk.

def _leg(d, prefix, leg, w, swing, lift):
    """One leg's step at phase w (T,): swings forward while cos w > 0 and folds meanwhile."""
    fold = lift * (0.5 + 0.5 * np.cos(w)) ** 2  # smooth, peaks at mid-swing, 0 at mid-stance
    if leg == "front":
        d.update({prefix + "shoulder.swing": swing * np.sin(w), prefix + "elbow.flex": 0.6 * fold,
                  prefix + "wrist.flex": 1.1 * fold, prefix + "front_paw.flex": 0.3 * fold})
    else:
        d.update({prefix + "hip.swing": swing * np.sin(w), prefix + "knee.flex": 0.8 * fold,
                  prefix + "hock.flex": 0.8 * fold, prefix + "hind_paw.flex": 0.3 * fold})


def _gait(t, freq, phase, side, lags, swing, lift):
    """Four legs with footfall lags (cycle fractions) {"LF", "RF", "LH", "RH"}; side -1 mirrors."""
    d = {}
    for key, lag in lags.items():
        left = (key[0] == "L") == (side > 0)
        _leg(d, "left_" if left else "right_", "front" if key[1] == "F" else "hind",
             2 * np.pi * (freq * t - lag) + phase, swing, lift)
    return d


def walk(t, amp=1.0, freq=0.9, phase=0.0, side=1):
    # 4-beat lateral sequence: left hind, left fore, right hind, right fore
    d = _gait(t, freq, phase, side, {"LH": 0.0, "LF": 0.25, "RH": 0.5, "RF": 0.75}, 0.3 * amp, 0.6 * amp)
    w = 2 * np.pi * freq * t + phase
    d["neck1.flex"] = 0.06 * amp * np.sin(2 * w)  # the head nods twice a stride
    return d, np.stack([0 * t, 0.014 * MEAN_WITHERS * amp * np.cos(2 * w), 0 * t], axis=1)


def trot(t, amp=1.0, freq=1.5, phase=0.0, side=1):
    # diagonal pairs in unison: left fore with right hind, then right fore with left hind
    d = _gait(t, freq, phase, side, {"LF": 0.0, "RH": 0.0, "RF": 0.5, "LH": 0.5}, 0.38 * amp, 0.9 * amp)
    w = 2 * np.pi * freq * t + phase
    d["spine.side"] = 0.04 * amp * np.sin(w)
    # a suspension after each diagonal push: the body rises twice a stride
    return d, np.stack([0 * t, 0.03 * MEAN_WITHERS * amp * np.cos(2 * w), 0 * t], axis=1)


def gallop(t, amp=1.0, freq=1.6, phase=0.0, side=1):
    # transverse gallop, left lead: right hind, left hind, right fore, left fore, suspension
    d = _gait(t, freq, phase, side, {"RH": 0.0, "LH": 0.1, "RF": 0.38, "LF": 0.48}, 0.5 * amp, 0.85 * amp)
    gather = np.sin(2 * np.pi * (freq * t - 0.05) + phase)  # hind legs forward: the back rounds
    d.update({"spine.flex": 0.25 * amp * gather, "chest.flex": 0.15 * amp * gather,
              "pelvis.pitch": 0.08 * amp * gather, "tail1.lift": 0.2 + 0.15 * amp * gather,
              "neck1.flex": -0.2 * amp * gather})  # the head counters the back
    # one suspension per stride, with the legs gathered under the body
    return d, np.stack([0 * t, MEAN_WITHERS * amp * (0.01 + 0.03 * gather), 0 * t], axis=1)


def sit(t, amp=1.0, freq=0.25, phase=0.0, side=1):
    c = motions.raised_cosine(t, freq, phase)
    c = c * c * (3 - 2 * c)  # linger sitting and standing
    pitch = 0.55 * amp * c  # the body tips nose-up about the pelvis
    # the hind legs fold under, the forelegs stay upright, the head stays level
    d = {"pelvis.pitch": pitch, "neck1.flex": 0.25 * amp * c, "head.flex": 0.4 * amp * c}
    for p in ("left_", "right_"):
        d.update({p + "hip.swing": 0.65 * amp * c, p + "knee.flex": 1.6 * amp * c, p + "hock.flex": 1.6 * amp * c,
                  p + "hind_paw.flex": 0.7 * amp * c, p + "shoulder.swing": -pitch})
    d.update({f"tail{i}.lift": (0.5 - 0.1 * i) * amp * c for i in (1, 2, 3)})  # the tail lies on the floor
    # Lower the body so the fore paws stay on the floor (the shoulder rises as the body tips).
    return d, np.stack([0 * t, -0.34 * MEAN_WITHERS * amp * c, 0 * t], axis=1)


def head_turn(t, amp=1.0, freq=0.35, phase=0.0, side=1):
    w = 2 * np.pi * freq * t + phase
    turn = amp * side * np.sin(w)
    d = {"neck1.turn": 0.45 * turn, "neck2.turn": 0.45 * turn, "head.turn": 0.5 * turn,
         "head.tilt": 0.2 * turn, "neck1.flex": 0.15 * amp * (0.5 - 0.5 * np.cos(2 * w))}
    return d, np.zeros((len(t), 3))


def tail_wag(t, amp=1.0, freq=1.6, phase=0.0, side=1):
    w = 2 * np.pi * freq * t + phase
    # a wave running down the tail, raised happily; the rump sways against it
    d = {f"tail{i}.wag": (0.3 + 0.08 * i) * amp * side * np.sin(w - 0.6 * (i - 1)) for i in (1, 2, 3)}
    d.update({"tail1.lift": np.full_like(t, 0.5 * amp), "tail2.lift": np.full_like(t, 0.2 * amp),
              "pelvis.yaw": -0.05 * amp * side * np.sin(w)})
    return d, np.zeros((len(t), 3))


FAMILIES = {f.__name__: f for f in (walk, trot, gallop, sit, head_turn, tail_wag)}
SEEN_FAMILIES = ("walk", "trot", "sit", "tail_wag")
#: Never seen in training: a new gait and a new kind of movement.
UNSEEN_FAMILIES = ("gallop", "head_turn")


class Motion(motions.Motion):
    """One sampled quadruped motion: a family of this module's FAMILIES and its parameters (amp, freq Hz, phase rad, side +-1)."""

    library = FAMILIES
    to_rotations = staticmethod(dofs_to_rotations)
    dof_table = DOFS


def sample_motion(rng: np.random.Generator, families=SEEN_FAMILIES) -> Motion:
    """A random motion from one of `families`: amplitude, speed, phase and side (data_gen.motions)."""
    return motions.sample_motion(rng, families, Motion)


def pose(template: Template, shape: QuadrupedShape, motion: Motion, times) -> np.ndarray:
    """Vertices (T, N, 3) float64, metres: the shaped animal doing `motion` at times (T,) s."""
    return animate(template, *shaped_rest(template, shape), motion, times, shape.root_scale)
