"""Shape spaces, for any body: truncated-normal sampling and the bone-driven deformation of a template.

A body's shape space (`data_gen.bodies.<name>.shape`) is a DISTRIBUTION {parameter: (mean,
sd)}, each parameter drawn independently as mean + sd * z with z ~ N(0, 1) truncated to
+-TRUNCATION, and a `shaped_rest` that applies a shape like SMPL's shape blend shapes, but
driven by the skeleton: each vertex follows its skinning weights, and each bone scales its
part along the bone (length) and across it (girth), carried by re-solved rest joints
(`scale_bones`). Because the deformation is a function of rest position and weights only,
it acts the same at every resolution.

Dimensions: N vertices, J joints.
"""
from __future__ import annotations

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
