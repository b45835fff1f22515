"""The hand's template: MANO's 16-joint layout, one closed triangle mesh (`template`).

Conventions: metres, Y up, a RIGHT hand with the palm facing -Z, fingers pointing +Y and
the thumb towards -X; the wrist joint (the root) at the origin; every joint's rest frame
aligned with the world axes. The rest pose is a flat hand with the fingers slightly spread,
so each finger is its own surface up to the web at the palm.

Meshing scale: `template.UNION_K` (a 12 mm smooth-union fillet) is sized for a human body.
At hand scale it would swell every knuckle by k ln 2 = 8 mm and web fingers less than 4 cm
apart (this hand's build then fails: fused fingers make handles). The smooth union is
scale-covariant, so `template` builds the hand at BUILD_SCALE times its size (a 4 mm fillet
at hand scale) and scales the mesh back: same build code, hand-sized fillets.

Dimensions: N vertices, J = 16 joints.
"""
from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

from ...sdf import Ellipsoid, RoundCone
from ...skeleton import Skeleton
from ...template import Resolution, Template, build_template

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

# Finger -> (knuckle (m), spread angle towards the thumb (rad), phalanx lengths (m), radii at
# mcp, pip, dip and tip (m)). Radii are the primitives'; the 4 mm fillet adds ~1-3 mm.
FINGER_GEOMETRY = {
    "index": ((-0.025, 0.087, 0.0), 0.19, (0.040, 0.024, 0.021), (0.0082, 0.0074, 0.0066, 0.0060)),
    "middle": ((-0.004, 0.091, 0.0), 0.02, (0.045, 0.028, 0.023), (0.0084, 0.0076, 0.0068, 0.0061)),
    "ring": ((0.016, 0.087, 0.0), -0.16, (0.042, 0.026, 0.022), (0.0080, 0.0072, 0.0065, 0.0058)),
    "pinky": ((0.034, 0.078, 0.0), -0.34, (0.032, 0.020, 0.019), (0.0071, 0.0064, 0.0058, 0.0052)),
}
_THUMB_CMC = np.array([-0.020, 0.024, -0.010])
THUMB_DIR = np.array([-0.62, 0.74, -0.22]) / np.linalg.norm([-0.62, 0.74, -0.22])
_THUMB_LENGTHS = (0.044, 0.031, 0.027)
_THUMB_RADII = (0.0125, 0.0098, 0.0088, 0.0076)


def unit(v) -> np.ndarray:
    """v (3,) scaled to length 1, float64."""
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def finger_dir(angle: float) -> np.ndarray:
    """A finger's direction (3,) at rest: +Y turned by `angle` (rad) towards the thumb (-X)."""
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
    out = [(f, np.asarray(k), finger_dir(a), ls, rs) for f, (k, a, ls, rs) in FINGER_GEOMETRY.items()]
    return out + [("thumb", _THUMB_CMC, THUMB_DIR, _THUMB_LENGTHS, _THUMB_RADII)]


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
