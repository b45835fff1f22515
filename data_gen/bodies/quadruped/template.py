"""The quadruped's template: a 25-joint four-legged body, one closed triangle mesh (`template`).

A body from a small dog to a pony with horse-like proportions (its shape space, `shape`).
The mean animal is a large dog, 0.65 m at the withers, standing square with its legs
straight down. Conventions as everywhere: metres, Y up, head towards +Z, the animal's left
is +X, paws on y = 0 at rest, every joint's rest frame aligned with the world axes.

Dimensions: N vertices, J = 25 joints.
"""
from __future__ import annotations

import functools

import numpy as np
from scipy.spatial.transform import Rotation

from ...sdf import Ellipsoid, RoundCone
from ...skeleton import Skeleton
from ...template import Resolution, Template, build_template

NAME = "quadruped"
LEGS = ("front", "hind")
SEGMENTS = {"front": ("shoulder", "elbow", "wrist", "front_paw"), "hind": ("hip", "knee", "hock", "hind_paw")}
JOINT_NAMES = ("pelvis", "spine", "chest", "neck1", "neck2", "head", "tail1", "tail2", "tail3") + tuple(
    f"{side}_{seg}" for leg in LEGS for side in ("left", "right") for seg in SEGMENTS[leg])
JOINT_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}
J = JOINT_INDEX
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
TAIL_TIP = np.array([0.0, -0.11, -0.07])  # from tail3, the end of the last tail segment
WITHERS_TOP = 0.15 * _DESIGN  # top of the chest ellipsoid above the chest joint (m): the withers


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
        return RoundCone(tuple(k * np.asarray(a)), tuple(k * np.asarray(b)), k * ra, k * rb, J[owner])

    def ell(centre, radii, owner, rotation=np.eye(3)):
        return Ellipsoid(tuple(k * np.asarray(centre)), tuple(k * np.asarray(radii)), J[owner], rotation)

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
        cone(r["tail3"], r["tail3"] + TAIL_TIP, 0.026, 0.02, "tail3"),
    ]
    for side, sign in (("left_", 1.0), ("right_", -1.0)):
        # flat ears, tilted 20 degrees outwards
        ear = Rotation.from_rotvec([0, 0, -0.35 * sign]).as_matrix()
        prims.append(ell(head + [0.055 * sign, 0.1, 0.01], (0.014, 0.05, 0.032), "head", ear))
        for leg, (r0, r1, r2) in (("front", (0.062, 0.045, 0.035)), ("hind", (0.08, 0.05, 0.035))):
            a, b, c, paw = (side + s for s in SEGMENTS[leg])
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
    return build_template(f"{NAME}-{resolution}", skeleton, primitives(skeleton), RESOLUTIONS[resolution],
                          reference=None)
