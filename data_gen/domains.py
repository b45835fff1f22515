"""The body domains triplets can be drawn from: the human, a quadruped, a hand.

Each domain is one body package (`data_gen.bodies.<name>`, imported on first use) bundled
the same way: a template builder, a shape space, a motion library with its seen / unseen
split, posing, and its size range (`scale`, the largest bounding-box side in metres, a
factor of ten wide: user meshes outside it are taken to be in other units).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Domain:
    """What `make_triplet` needs from a kind of body.

    Attributes:
        name: "human", "quadruped" or "hand".
        template: resolution name -> Template. resolutions: the names it accepts, coarse to fine.
        shape: the body's Shape class (keyword arguments: the parameters of `distribution`).
        distribution: parameter -> (mean, sd) of the shape space (z truncated to +-shapes.TRUNCATION).
        sample_shape: rng -> shape (with .to_dict()). shaped_rest: (template, shape) -> (vertices, skeleton).
        sample_motion: (rng, families) -> Motion. pose: (template, shape, motion, times) -> (T, N, 3).
        motion: the domain's Motion class (`Motion.typical(family)` is a family at its typical parameters).
        families: every motion family; seen / unseen: the split (disjoint, covering families).
        scale: (lo, hi) metres, hi = 10 lo.
        seed_tag: appended to (seed, split, index) in the seed sequence of the domain's samples.
        extremity_mask: (rest vertices, faces, skeleton) -> (F,) bool near the hands, head and
            feet, for the `subdivided_extremities` variant; None where the body defines none.
        out_of_range_shape: (rng, z_range) -> a shape outside the training truncation, for the
            `out_of_range` variant; None where the body defines none.
        mirror_symmetric: the mirror image (x -> -x) of a body and of its motion is a body and a
            motion of the domain (its DOFs are `dofs.mirrored_dofs`); False for the right hand.
    """

    name: str
    template: Callable
    resolutions: tuple[str, ...]
    shape: type
    distribution: dict
    sample_shape: Callable
    shaped_rest: Callable
    sample_motion: Callable
    pose: Callable
    motion: type
    families: tuple[str, ...]
    seen: tuple[str, ...]
    unseen: tuple[str, ...]
    scale: tuple[float, float]
    seed_tag: tuple[int, ...]
    extremity_mask: Callable | None = None
    out_of_range_shape: Callable | None = None
    mirror_symmetric: bool = False


DOMAINS = ("human", "quadruped", "hand")
#: The human's samples were drawn before other domains existed: its seed sequence has no tag,
#: so they stay what they were; every other domain's carries its index in DOMAINS.
_SEED_TAGS = {"human": (), "quadruped": (1,), "hand": (2,)}
_CACHE: dict[str, Domain] = {}


def _load(name: str) -> Domain:
    body = importlib.import_module(f"data_gen.bodies.{name}")
    return Domain(
        name=body.NAME, template=body.template, resolutions=tuple(body.RESOLUTIONS), shape=body.Shape,
        distribution=body.DISTRIBUTION, sample_shape=body.sample_shape, shaped_rest=body.shaped_rest,
        sample_motion=body.sample_motion, pose=body.pose, motion=body.Motion, families=tuple(body.FAMILIES),
        seen=tuple(body.SEEN_FAMILIES), unseen=tuple(body.UNSEEN_FAMILIES), scale=tuple(body.SCALE),
        seed_tag=_SEED_TAGS[name], extremity_mask=getattr(body, "extremity_mask", None),
        out_of_range_shape=getattr(body, "out_of_range_shape", None),
        mirror_symmetric=getattr(body, "MIRROR_SYMMETRIC", False),
    )


def domain(name: str = "human") -> Domain:
    """The domain called `name` (one of DOMAINS)."""
    if name not in DOMAINS:
        raise ValueError(f"domain must be one of {DOMAINS}, got {name!r}")
    if name not in _CACHE:
        _CACHE[name] = _load(name)
    return _CACHE[name]
