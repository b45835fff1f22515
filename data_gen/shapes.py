"""Shape spaces, for any body: truncated-normal sampling and the bone-driven deformation of a template.

A body's shape space (`data_gen.bodies.<name>.shape`) is a DISTRIBUTION {parameter: (mean,
sd)}, each parameter drawn independently as mean + sd * z with z ~ N(0, 1) truncated to
+-TRUNCATION, and a `shaped_rest` that applies a shape like SMPL's shape blend shapes, but
driven by the skeleton: each vertex follows its skinning weights, and each bone scales its
part along the bone (length) and across it (girth), carried by re-solved rest joints
(`scale_bones`). Because the deformation is a function of rest position and weights only,
it acts the same at every resolution. A body declares its Shape class from its
DISTRIBUTION with `shape_space` (a frozen dataclass on `BodyShape`), so each parameter's
name and mean are written once.

Dimensions: N vertices, J joints, P shape parameters.
"""
from __future__ import annotations

from dataclasses import asdict, astuple, field, make_dataclass
from typing import ClassVar

import numpy as np

from .template import Template

#: Every body's shape space is truncated here (z in +-2.5 sd), so its bodies stay plausible.
TRUNCATION = 2.5


def truncated_normal(rng: np.random.Generator, distribution: dict, truncation: float) -> dict:
    """{name: mean + sd * z} for each (mean, sd) of `distribution`, z ~ N(0, 1) truncated to +-truncation."""
    values = {}
    for name, (mean, sd) in distribution.items():
        z = rng.standard_normal()
        while abs(z) > truncation:  # rejection keeps the truncated normal exact
            z = rng.standard_normal()
        values[name] = mean + sd * z
    return values


def outside_truncation(rng: np.random.Generator, distribution: dict, z_range: tuple[float, float]) -> dict:
    """{name: mean +- sd * |z|} for each (mean, sd) of `distribution`, |z| ~ U(z_range), a random sign each."""
    return {name: mean + sd * rng.choice((-1.0, 1.0)) * rng.uniform(*z_range)
            for name, (mean, sd) in distribution.items()}


class BodyShape:
    """What every body's Shape class shares; `shape_space` makes the classes (frozen dataclasses).

    Attributes (of the class, set by `shape_space`):
        distribution: parameter -> (mean, sd), the fields in this order.
        size_parameter: the parameter that gives the body's size (metres).
        floors: parameter -> the lowest value a drawn shape takes (a clip, e.g. a bulge >= 0).
    """

    distribution: ClassVar[dict[str, tuple[float, float]]] = {}
    size_parameter: ClassVar[str] = ""
    floors: ClassVar[dict[str, float]] = {}

    def to_dict(self) -> dict[str, float]:
        """{parameter: value}, in DISTRIBUTION order."""
        return asdict(self)

    def to_array(self) -> np.ndarray:
        """The values (P,) in DISTRIBUTION order."""
        return np.array(astuple(self))

    @property
    def root_scale(self) -> float:
        """The size parameter over its mean: a motion's root translation (a bob, a jump) scales with it."""
        return getattr(self, self.size_parameter) / self.distribution[self.size_parameter][0]

    @classmethod
    def sample(cls, rng: np.random.Generator) -> BodyShape:
        """One shape from the body's documented distribution: `truncated_normal` at TRUNCATION, then `floors`."""
        return cls._floored(truncated_normal(rng, cls.distribution, TRUNCATION))

    @classmethod
    def out_of_range(cls, rng: np.random.Generator, z_range: tuple[float, float]) -> BodyShape:
        """A shape with every parameter at mean +- sd * |z|, |z| ~ U(z_range), random sign, then `floors`.

        With z_range beyond TRUNCATION: a body outside the training distribution (data_gen.variants).
        """
        return cls._floored(outside_truncation(rng, cls.distribution, z_range))

    @classmethod
    def _floored(cls, values: dict[str, float]) -> BodyShape:
        return cls(**{**values, **{name: max(values[name], low) for name, low in cls.floors.items()}})


def shape_space(name: str, distribution: dict[str, tuple[float, float]], *, size: str, doc: str, module: str,
                floors: dict[str, float] | None = None, namespace: dict | None = None) -> type[BodyShape]:
    """A body's Shape class: a frozen `BodyShape` dataclass, a float field per parameter defaulting to its mean.

    Args:
        name: the class name. distribution: parameter -> (mean, sd), in field order.
        size: the parameter `root_scale` divides by its mean. doc: the class docstring (a line
            naming the shared methods is appended).
        module: the defining module's `__name__` (what pickle and autodoc look the class up by).
        floors: parameter -> the lowest value `sample` and `out_of_range` give it.
        namespace: further class attributes (e.g. a property).
    """
    fields = [(p, float, field(default=mean)) for p, (mean, _) in distribution.items()]
    # The shared methods are inherited, so autodoc leaves them off the class's page: name them there.
    doc += (f"\n\nA `data_gen.shapes.BodyShape`: `to_dict()`, `to_array()` (P,), `root_scale` ({size} over its "
            "mean), `sample(rng)` and `out_of_range(rng, z_range)`.")
    attrs = {"__doc__": doc, "__module__": module, "distribution": distribution, "size_parameter": size,
             "floors": dict(floors or {}), **(namespace or {})}
    return make_dataclass(name, fields, bases=(BodyShape,), namespace=attrs, frozen=True)


def along(direction: np.ndarray, length: float, girth: float) -> np.ndarray:
    """A bone's scale matrix (3, 3): `length` along `direction` (3,), `girth` across it."""
    a = direction / np.linalg.norm(direction)
    return length * np.outer(a, a) + girth * (np.eye(3) - np.outer(a, a))


def scale_bones(template: Template, scales: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply per-joint scale matrices (J, 3, 3) to a template's rest mesh (any body).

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
