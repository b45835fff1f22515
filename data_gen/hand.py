"""A procedural right hand: MANO's 16-joint layout, one closed triangle mesh, its shape
space and a motion library (fist, point, grasp, spread, wave, count, ...).

Conventions: metres, Y up, a RIGHT hand with the palm facing -Z, fingers pointing +Y and
the thumb towards -X; the wrist joint (the root) at the origin; every joint's rest frame
aligned with the world axes. The rest pose is a flat hand with the fingers slightly spread,
so each finger is its own surface up to the web at the palm.

Meshing scale: `template.UNION_K` (a 12 mm smooth-union fillet) is sized for a human body.
At hand scale it would swell every knuckle by k ln 2 = 8 mm and web fingers less than 4 cm
apart (this hand's build then fails: fused fingers make handles). The smooth union is
scale-covariant, so `template` builds the hand at BUILD_SCALE times its size (a 4 mm fillet
at hand scale) and scales the mesh back: same build code, hand-sized fillets.

Shape sampling (`sample_shape`): each parameter mean + sd * z, z ~ N(0, 1) truncated to
[-2.5, 2.5]: hand length m 0.19 +- 0.01 (0.165 .. 0.215, wrist joint to middle fingertip,
exact); palm width, palm thickness, finger length, finger girth, thumb length: factors.

Dimensions: T frames, N vertices, J = 16 joints.
"""
from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, replace

import numpy as np

from . import motions
from .dofs import compose_rotations
from .sdf import Ellipsoid, RoundCone
from .shapes import TRUNCATION, scale_bones, truncated_normal
from .skeleton import Skeleton
from .pose import animate
from .template import Resolution, Template, build_template

NAME = "hand"
FINGERS = ("index", "middle", "pinky", "ring")  # MANO's order, so joint indices match MANO's
JOINT_NAMES = ("wrist",) + tuple(f"{f}_{j}" for f in FINGERS for j in ("mcp", "pip", "dip")) + (
    "thumb_cmc", "thumb_mcp", "thumb_ip")  # the wrist, then mcp/pip/dip (the thumb: cmc/mcp/ip)
PARENTS = (-1,) + tuple(p for k in range(5) for p in (0, 3 * k + 1, 3 * k + 2))
JOINT_INDEX = {n: i for i, n in enumerate(JOINT_NAMES)}
J = JOINT_INDEX
CHAINS = {**{f: ("mcp", "pip", "dip") for f in FINGERS}, "thumb": ("cmc", "mcp", "ip")}

#: Exact vertex count; grid spacing, skinning softness in hand-scale metres (a finger is ~8 mm thick).
RESOLUTIONS = {"small": Resolution(vertices=1200, spacing=0.0015, skin_tau=0.003, skin_smoothing=4)}
BUILD_SCALE = 3.0
#: The largest bounding-box side of any hand, metres, at rest or posed (hi = 10 lo).
SCALE = (0.05, 0.5)

# Finger -> (knuckle (m), spread angle towards the thumb (rad), phalanx lengths (m), radii at
# mcp, pip, dip and tip (m)). Radii are the primitives'; the 4 mm fillet adds ~1-3 mm.
_FINGER_GEOMETRY = {
    "index": ((-0.025, 0.087, 0.0), 0.19, (0.040, 0.024, 0.021), (0.0082, 0.0074, 0.0066, 0.0060)),
    "middle": ((-0.004, 0.091, 0.0), 0.02, (0.045, 0.028, 0.023), (0.0084, 0.0076, 0.0068, 0.0061)),
    "ring": ((0.016, 0.087, 0.0), -0.16, (0.042, 0.026, 0.022), (0.0080, 0.0072, 0.0065, 0.0058)),
    "pinky": ((0.034, 0.078, 0.0), -0.34, (0.032, 0.020, 0.019), (0.0071, 0.0064, 0.0058, 0.0052)),
}
_THUMB_CMC = np.array([-0.020, 0.024, -0.010])
_THUMB_DIR = np.array([-0.62, 0.74, -0.22]) / np.linalg.norm([-0.62, 0.74, -0.22])
_THUMB_LENGTHS = (0.044, 0.031, 0.027)
_THUMB_RADII = (0.0125, 0.0098, 0.0088, 0.0076)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _finger_dir(angle: float) -> np.ndarray:
    return np.array([-np.sin(angle), np.cos(angle), 0.0])


def rest_skeleton() -> Skeleton:
    """The mean hand's rest joints (J, 3), metres, wrist at the origin."""
    joints = {"wrist": np.zeros(3)}
    for f, base, d, lengths, _ in _digits():
        for j, offset in zip(CHAINS[f], np.cumsum((0.0,) + lengths[:2])):
            joints[f"{f}_{j}"] = base + offset * d
    return Skeleton(JOINT_NAMES, PARENTS, np.array([joints[n] for n in JOINT_NAMES]))


def _digits():
    """(digit, base joint (3,) m, direction (3,), phalanx lengths (3,) m, radii (4,) m) for all five."""
    out = [(f, np.asarray(k), _finger_dir(a), ls, rs) for f, (k, a, ls, rs) in _FINGER_GEOMETRY.items()]
    return out + [("thumb", _THUMB_CMC, _THUMB_DIR, _THUMB_LENGTHS, _THUMB_RADII)]


def primitives(skeleton: Skeleton, scale: float = 1.0) -> list:
    """The hand's primitives for a rest skeleton, each owned by the joint that moves it.

    `scale` multiplies every radius and fixed offset (the skeleton carries its own size):
    `template` passes BUILD_SCALE with a skeleton scaled as much.
    """
    r, s = dict(zip(skeleton.names, skeleton.rest_joints)), scale
    w = r["wrist"]
    prims = [
        # a short forearm stump, oval like a wrist, and the palm, flat and widest at the knuckles
        Ellipsoid(tuple(w + s * np.array([0.003, -0.02, 0.0])), (0.022 * s, 0.04 * s, 0.015 * s), J["wrist"]),
        Ellipsoid(tuple(w + s * np.array([0.004, 0.045, -0.001])), (0.037 * s, 0.055 * s, 0.0125 * s), J["wrist"]),
        # the metacarpal heads: a bar from the index to the pinky knuckle, owned by the palm
        RoundCone(tuple(r["index_mcp"] - s * np.array([0.0, 0.008, 0.0])),
                  tuple(r["pinky_mcp"] - s * np.array([0.0, 0.008, 0.0])), 0.0092 * s, 0.0085 * s, J["wrist"]),
    ]
    for f, _, d, lengths, radii in _digits():  # three phalanges, joint to joint, then the fingertip
        ends = [r[f"{f}_{j}"] for j in CHAINS[f]]
        ends.append(ends[2] + s * (lengths[2] - radii[3]) * d)
        prims += [RoundCone(tuple(ends[i]), tuple(ends[i + 1]), s * radii[i], s * radii[i + 1], J[f"{f}_{j}"])
                  for i, j in enumerate(CHAINS[f])]
    return prims


@functools.lru_cache(maxsize=None)  # the cache key's repr of every primitive costs ~9 ms a call
def template(resolution: str = "small") -> Template:
    """The hand template ("small": 1,200 vertices), built once and cached on disk."""
    if resolution not in RESOLUTIONS:
        raise ValueError(f"resolution must be one of {sorted(RESOLUTIONS)}, got {resolution!r}")
    res, s, sk = RESOLUTIONS[resolution], BUILD_SCALE, rest_skeleton()
    big = Skeleton(sk.names, sk.parents, sk.rest_joints * s)
    built = build_template(f"{NAME}-{resolution}", big, primitives(big, s),
                           replace(res, spacing=res.spacing * s, skin_tau=res.skin_tau * s), reference=None)
    return replace(built, vertices=built.vertices / s, skeleton=sk)  # back to hand size


# ---- shape space ----------------------------------------------------------------------

#: (mean, sd) of each parameter; z is truncated to +-TRUNCATION sd.
DISTRIBUTION = {
    "hand_length": (0.19, 0.01),
    "palm_width": (1.0, 0.06),
    "palm_thickness": (1.0, 0.08),
    "finger_length": (1.0, 0.06),
    "finger_girth": (1.0, 0.08),
    "thumb_length": (1.0, 0.06),
}


@dataclass(frozen=True)
class HandShape:
    """Hand measurements: hand_length in metres (wrist joint to middle fingertip), the rest factors."""

    hand_length: float = 0.19
    palm_width: float = 1.0
    palm_thickness: float = 1.0
    finger_length: float = 1.0
    finger_girth: float = 1.0
    thumb_length: float = 1.0

    @property
    def root_scale(self) -> float:
        """Hand length relative to the mean hand (the root motion scales with it)."""
        return self.hand_length / DISTRIBUTION["hand_length"][0]

    def to_dict(self) -> dict:
        return asdict(self)


def sample_shape(rng: np.random.Generator) -> HandShape:
    """One shape from the documented distribution (module docstring)."""
    return HandShape(**truncated_normal(rng, DISTRIBUTION, TRUNCATION))


def _bone_scales(skeleton: Skeleton, shape: HandShape) -> np.ndarray:
    """Per-joint scale matrices (J, 3, 3) acting on offsets from that joint, in rest axes."""
    rest = skeleton.rest_joints
    scales = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))
    scales[J["wrist"]] = np.diag([shape.palm_width, 1.0, shape.palm_thickness])
    for f, names in CHAINS.items():  # along the digit (length) and across it (girth)
        a = _unit(rest[J[f"{f}_{names[1]}"]] - rest[J[f"{f}_{names[0]}"]])  # digits are straight at rest
        length = shape.thumb_length if f == "thumb" else shape.finger_length
        for n in names:
            scales[J[f"{f}_{n}"]] = length * np.outer(a, a) + shape.finger_girth * (np.eye(3) - np.outer(a, a))
    return scales


def shaped_rest(template: Template, shape: HandShape) -> tuple[np.ndarray, Skeleton]:
    """The shaped rest mesh (N, 3) float64 metres, wrist at the origin, and its Skeleton (J, 3)."""
    sk = template.skeleton
    verts, joints = scale_bones(template, _bone_scales(sk, shape))
    # Then scale the whole hand about the wrist to the sampled length (to the highest tip).
    wrist = joints[J["wrist"]]
    k = shape.hand_length / (verts[:, 1].max() - wrist[1])
    return wrist + (verts - wrist) * k, Skeleton(sk.names, sk.parents, wrist + (joints - wrist) * k)


# ---- degrees of freedom ---------------------------------------------------------------

def _bend_axis(direction, towards) -> np.ndarray:
    """The axis about which a positive angle turns `direction` towards `towards` (unit)."""
    d = _unit(direction)
    b = _unit(np.asarray(towards, dtype=np.float64) - (np.dot(towards, d)) * d)
    return np.cross(d, b)


def _dof_table() -> dict:
    # Per joint, DOFs compose in table order, flexion last (it acts on the abducted digit).
    table = {"wrist.deviate": ((0.0, 0.0, -1.0), (-0.35, 0.55)),  # positive: ulnar, towards the pinky
             "wrist.flex": ((-1.0, 0.0, 0.0), (-1.1, 1.2))}       # positive: palm-wards
    # positive abduction: away from the middle finger (the middle's: towards the thumb)
    abduct = {"index": (1, (-0.3, 0.35)), "middle": (1, (-0.25, 0.25)),
              "ring": (-1, (-0.3, 0.3)), "pinky": (-1, (-0.3, 0.45))}
    for f, (_, angle, _, _) in _FINGER_GEOMETRY.items():
        flex = _bend_axis(_finger_dir(angle), (0.0, 0.0, -1.0))  # curl towards the palm (-Z)
        table[f"{f}_mcp.abduct"] = ((0.0, 0.0, float(abduct[f][0])), abduct[f][1])
        for j, lim in (("mcp", (-0.35, 1.6)), ("pip", (0.0, 1.9)), ("dip", (-0.1, 1.3))):
            table[f"{f}_{j}.flex"] = (flex, lim)
    # The thumb: opposition is a pronation about the metacarpal, palmar abduction lifts it
    # off the palm plane (-Z), flexion sweeps it across the palm (+X); its pad bends
    # towards the palm's centre.
    table["thumb_cmc.oppose"] = (-_THUMB_DIR, (-0.2, 1.0))
    table["thumb_cmc.abduct"] = (_bend_axis(_THUMB_DIR, (0.0, 0.0, -1.0)), (-0.2, 0.9))
    table["thumb_cmc.flex"] = (_bend_axis(_THUMB_DIR, (1.0, 0.0, 0.0)), (-0.45, 0.8))
    pad = (0.8, 0.0, -0.6)
    table["thumb_mcp.flex"] = (_bend_axis(_THUMB_DIR, pad), (-0.2, 1.0))
    table["thumb_ip.flex"] = (_bend_axis(_THUMB_DIR, pad), (-0.3, 1.4))
    return {k: (_unit(a), lim) for k, (a, lim) in table.items()}


#: "joint.dof" -> (unit axis in the joint's rest frame, (low, high) radians).
DOFS: dict[str, tuple[np.ndarray, tuple[float, float]]] = _dof_table()


def dofs_to_rotations(dofs: dict[str, np.ndarray], num_frames: int) -> np.ndarray:
    """Joint rotations (T, J, 3, 3) from {"joint.dof": (T,) radians}, composed in `DOFS` order."""
    return compose_rotations(dofs, num_frames, DOFS, J, len(JOINT_NAMES))


# ---- motion families ------------------------------------------------------------------
# Each takes times (T,) and its parameters and returns ({dof: (T,) radians}, root (T, 3) m).

def _step(x):
    """A C2 smooth step from 0 (x <= 0) to 1 (x >= 1)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10 - 15 * x + 6 * x * x)


def _curl(d, finger, c, mcp, pip, dip):
    d[f"{finger}_mcp.flex"], d[f"{finger}_pip.flex"], d[f"{finger}_dip.flex"] = mcp * c, pip * c, dip * c
    return d


def _thumb(d, c, oppose, abduct, flex, mcp, ip):
    d.update({"thumb_cmc.oppose": oppose * c, "thumb_cmc.abduct": abduct * c, "thumb_cmc.flex": flex * c,
              "thumb_mcp.flex": mcp * c, "thumb_ip.flex": ip * c})
    return d


def _tuck(d, c):
    """The thumb folded over the curled index and middle fingers (c = 0 .. 1)."""
    return _thumb(d, c, 0.55, 0.45, 0.1, 0.9, 0.65)


def fist(t, amp=1.0, freq=0.5, phase=0.0, side=1):
    d = _tuck({}, amp * motions.raised_cosine(t, freq, phase))
    for i, f in enumerate(("pinky", "ring", "middle", "index")):  # the pinky leads, a little
        _curl(d, f, amp * motions.raised_cosine(t - 0.06 * i, freq, phase), 1.45, 1.7, 1.0)
    return d, np.zeros((len(t), 3))


def point(t, amp=1.0, freq=0.4, phase=0.0, side=1):
    c = amp * motions.raised_cosine(t, freq, phase)
    d = _tuck({"index_mcp.flex": 0.1 * c, "index_pip.flex": 0.05 * c, "wrist.flex": 0.2 * c,
               "wrist.deviate": 0.1 * side * c}, c)
    for f in ("middle", "ring", "pinky"):
        _curl(d, f, c, 1.45, 1.7, 1.0)
    return d, np.zeros((len(t), 3))


def grasp(t, amp=1.0, freq=0.4, phase=0.0, side=1):
    """A cylindrical power grasp (a ~4 cm bar), the thumb opposed around it."""
    c = amp * motions.raised_cosine(t, freq, phase)
    d = _thumb({"wrist.flex": -0.2 * c, "wrist.deviate": 0.15 * c}, c, 0.7, 0.5, 0.45, 0.1, 0.6)
    for f in FINGERS:
        _curl(d, f, c, 0.9, 1.15, 0.6)
    return d, np.zeros((len(t), 3))


def spread(t, amp=1.0, freq=0.5, phase=0.0, side=1):
    c = amp * motions.raised_cosine(t, freq, phase)  # 0: fingers together .. 1: splayed, and a little extended
    d = {"index_mcp.abduct": -0.17 + 0.5 * c, "middle_mcp.abduct": -0.02 + 0.06 * c,
         "ring_mcp.abduct": -0.15 + 0.42 * c, "pinky_mcp.abduct": -0.3 + 0.7 * c, "thumb_cmc.flex": 0.15 - 0.55 * c}
    d.update({f"{f}_mcp.flex": 0.1 - 0.3 * c for f in FINGERS})
    return d, np.zeros((len(t), 3))


def wave(t, amp=1.0, freq=1.2, phase=0.0, side=1):
    """Waving goodbye: the wrist swings side to side, the open fingers lag a little."""
    w = 2 * np.pi * freq * t + phase
    d = {"wrist.deviate": 0.12 + 0.4 * amp * side * np.sin(w), "wrist.flex": 0.15 * amp * np.sin(w + 0.6)}
    for f in FINGERS:
        _curl(d, f, 0.5 + 0.5 * amp * np.sin(w - 0.8), 0.2, 0.15, 0.1)
    return d, np.stack([0.015 * amp * side * np.sin(w), 0 * t, 0 * t], axis=1)


def count(t, amp=1.0, freq=0.25, phase=0.0, side=1):
    """From a fist the digits rise one after another (index first; thumb first for side = -1), then close."""
    u = np.mod(freq * t + phase / (2 * np.pi), 1.0)
    order = ("index", "middle", "ring", "pinky")
    order = order + ("thumb",) if side > 0 else ("thumb",) + order
    close = _step((u - 0.84) / 0.13)  # 0 at u = 0 and 1 as u -> 1, so cycles join smoothly
    d = {}
    for i, f in enumerate(order):
        curl = amp * (1.0 - _step((u - 0.06 - 0.15 * i) / 0.13) * (1.0 - close))
        if f == "thumb":
            _tuck(d, curl)
        else:
            _curl(d, f, curl, 1.45, 1.7, 1.0)
    return d, np.zeros((len(t), 3))


def pinch(t, amp=1.0, freq=0.5, phase=0.0, side=1):
    """The thumb and index tips meet, the other fingers follow loosely."""
    c = amp * motions.raised_cosine(t, freq, phase)
    d = _curl(_thumb({}, c, 0.55, 0.35, 0.3, 0.05, 0.7), "index", c, 0.75, 0.9, 0.5)
    for f, k in (("middle", 0.4), ("ring", 0.5), ("pinky", 0.6)):
        _curl(d, f, c, k, 0.8 * k, 0.5 * k)
    return d, np.zeros((len(t), 3))


def tap(t, amp=1.0, freq=0.8, phase=0.0, side=1):
    """Fingers tapping on a table in turn, pinky to index (index to pinky for side = -1)."""
    d = {"wrist.flex": 0.25 + 0 * t}
    for i, f in enumerate(("pinky", "ring", "middle", "index")[::1 if side > 0 else -1]):
        s = np.sin(2 * np.pi * freq * t + phase - 0.5 * np.pi * i)
        _curl(d, f, 0.2 + 0.6 * amp * np.clip(s, 0.0, 1.0) ** 2, 1.0, 0.6, 0.3)
    return d, np.zeros((len(t), 3))


FAMILIES = {f.__name__: f for f in (fist, point, grasp, spread, wave, count, pinch, tap)}
#: Families used for training (and tested on held-out parameter seeds); the unseen are test only.
SEEN_FAMILIES = ("fist", "point", "spread", "wave", "pinch", "tap")
UNSEEN_FAMILIES = ("count", "grasp")


class Motion(motions.Motion):
    """One sampled hand motion: a family of this module's FAMILIES and its parameters (amp, freq Hz, phase rad, side +-1)."""

    library = FAMILIES
    to_rotations = staticmethod(dofs_to_rotations)
    dof_table = DOFS


def sample_motion(rng: np.random.Generator, families=SEEN_FAMILIES) -> Motion:
    """A random motion from one of `families`: amplitude, speed, phase and side (data_gen.motions)."""
    return motions.sample_motion(rng, families, Motion)


def pose(template: Template, shape: HandShape, motion: Motion, times) -> np.ndarray:
    """The shaped hand doing `motion` at times (T,) seconds: (T, N, 3) float64 vertices, metres (LBS)."""
    return animate(template, *shaped_rest(template, shape), motion, times, shape.root_scale)
