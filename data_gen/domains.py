"""The body domains triplets can be drawn from: the human, a quadruped, a hand.

Each domain bundles a template builder, a shape space, a motion library with its seen /
unseen split, posing, and its size range (`scale`, the largest bounding-box side in metres,
a factor of ten wide: user meshes outside it are taken to be in other units). The
quadruped and hand modules are imported on first use.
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
        template: resolution name -> Template. resolutions: the names it accepts.
        sample_shape: rng -> shape (with .to_dict()). shaped_rest: (template, shape) -> (vertices, skeleton).
        sample_motion: (rng, families) -> Motion. pose: (template, shape, motion, times) -> (T, N, 3).
        motion: the domain's Motion class (`Motion.typical(family)` is a family at its typical parameters).
        families: every motion family; seen / unseen: the split (disjoint, covering families).
        scale: (lo, hi) metres, hi = 10 lo.
    """

    name: str
    template: Callable
    resolutions: tuple[str, ...]
    sample_shape: Callable
    shaped_rest: Callable
    sample_motion: Callable
    pose: Callable
    motion: type
    families: tuple[str, ...]
    seen: tuple[str, ...]
    unseen: tuple[str, ...]
    scale: tuple[float, float]


def _human() -> Domain:
    from .humanoid import RESOLUTIONS, humanoid
    from .motions import FAMILIES, SEEN_FAMILIES, UNSEEN_FAMILIES, Motion, sample_motion
    from .pose import pose
    from .shapes import sample_shape, shaped_rest

    return Domain("human", humanoid, tuple(RESOLUTIONS), sample_shape, shaped_rest, sample_motion, pose, Motion,
                  tuple(FAMILIES), tuple(SEEN_FAMILIES), tuple(UNSEEN_FAMILIES), (0.3, 3.0))


def _module(name: str) -> Domain:
    m = importlib.import_module(f"data_gen.{name}")
    return Domain(m.NAME, m.template, tuple(m.RESOLUTIONS), m.sample_shape, m.shaped_rest, m.sample_motion,
                  m.pose, m.Motion, tuple(m.FAMILIES), tuple(m.SEEN_FAMILIES), tuple(m.UNSEEN_FAMILIES), tuple(m.SCALE))


DOMAINS = ("human", "quadruped", "hand")
_CACHE: dict[str, Domain] = {}


def domain(name: str = "human") -> Domain:
    """The domain called `name` (one of DOMAINS)."""
    if name not in DOMAINS:
        raise ValueError(f"domain must be one of {DOMAINS}, got {name!r}")
    if name not in _CACHE:
        _CACHE[name] = _human() if name == "human" else _module(name)
    return _CACHE[name]
