"""Signed distance primitives for building template bodies, and their meshing.

A body is a smooth union of primitives (round cones for limbs, oriented ellipsoids for the
torso and head), each owned by the joint that moves it. The same per-primitive distances
give the smooth union (the surface), its soft partition (skinning weights) and the blend of
surface detail (cloth folds), so all three agree.

Dimensions: P query points, K primitives.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class RoundCone:
    """A capsule whose radius goes linearly from `ra` at `a` to `rb` at `b` (metres)."""

    a: tuple[float, float, float]
    b: tuple[float, float, float]
    ra: float
    rb: float
    owner: int
    folds: bool = False

    def distance(self, p: np.ndarray) -> np.ndarray:
        """Exact signed distance (P,) for points (P, 3) (Quilez's round cone)."""
        a, b = np.asarray(self.a), np.asarray(self.b)
        ba = b - a
        l2 = ba @ ba
        rr = self.ra - self.rb
        a2 = l2 - rr * rr
        pa = p - a
        y = pa @ ba
        z = y - l2
        x2 = np.sum((pa * l2 - y[:, None] * ba) ** 2, axis=1)
        y2 = y * y * l2
        z2 = z * z * l2
        k = np.sign(rr) * rr * rr * x2
        far_b = np.sqrt(x2 + z2) / l2 - self.rb
        far_a = np.sqrt(x2 + y2) / l2 - self.ra
        side = (np.sqrt(x2 * a2 / l2) + y * rr) / l2 - self.ra
        return np.where(np.sign(z) * a2 * z2 > k, far_b, np.where(np.sign(y) * a2 * y2 < k, far_a, side))

    def axis_coordinates(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arc length along the axis (P,) in metres and angle around it (P,) in radians."""
        a, b = np.asarray(self.a), np.asarray(self.b)
        axis = (b - a) / np.linalg.norm(b - a)
        u = np.cross(axis, [0.0, 0.0, 1.0])
        if np.linalg.norm(u) < 1e-6:
            u = np.cross(axis, [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(axis, u)
        rel = p - a
        return rel @ axis, np.arctan2(rel @ w, rel @ u)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        r = max(self.ra, self.rb)
        pts = np.array([self.a, self.b])
        return pts.min(0) - r, pts.max(0) + r


@dataclass(frozen=True)
class Ellipsoid:
    """An axis-aligned ellipsoid with centre and radii (metres), optionally rotated."""

    centre: tuple[float, float, float]
    radii: tuple[float, float, float]
    owner: int
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    folds: bool = False

    def distance(self, p: np.ndarray) -> np.ndarray:
        """Approximate signed distance (P,) for points (P, 3) (Quilez's bound, exact on the surface)."""
        q = (p - np.asarray(self.centre)) @ self.rotation  # into the ellipsoid's frame
        r = np.asarray(self.radii)
        k0 = np.linalg.norm(q / r, axis=1)
        k1 = np.maximum(np.linalg.norm(q / (r * r), axis=1), 1e-12)
        return k0 * (k0 - 1.0) / k1

    def axis_coordinates(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height along the ellipsoid's Y axis (P,) and angle around it (P,)."""
        q = (p - np.asarray(self.centre)) @ self.rotation
        return q[:, 1], np.arctan2(q[:, 0], q[:, 2])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        ext = np.abs(self.rotation) @ np.asarray(self.radii)
        c = np.asarray(self.centre)
        return c - ext, c + ext


def primitive_distances(primitives, points: np.ndarray) -> np.ndarray:
    """Signed distances (P, K) from points (P, 3) to every primitive."""
    return np.stack([prim.distance(points) for prim in primitives], axis=1)


def owner_softmax(distances: np.ndarray, owners: np.ndarray, num_owners: int, tau: float) -> np.ndarray:
    """Soft partition of points between owners (joints), (P, num_owners), rows sum to 1.

    An owner's distance is the smallest over its primitives; weights fall off as
    exp(-d / tau), so a point on one limb's surface belongs to that limb and points near
    a joint are shared smoothly between the two bones.
    """
    per_owner = np.full((distances.shape[0], num_owners), np.inf)
    for j in range(num_owners):
        cols = owners == j
        if cols.any():
            per_owner[:, j] = distances[:, cols].min(axis=1)
    logits = -(per_owner - per_owner.min(axis=1, keepdims=True)) / tau
    w = np.exp(logits)
    return w / w.sum(axis=1, keepdims=True)


def fold_height(prim, p: np.ndarray, wavelength: float, amplitude: float) -> np.ndarray:
    """Cloth-like fold displacement (P,) in metres: wavy rings around the primitive's axis."""
    s, theta = prim.axis_coordinates(p)
    # The ring phase wanders with the angle so folds look like buckled cloth, not grooves.
    phase = 2.0 * np.pi * s / wavelength + 0.9 * np.sin(3.0 * theta) + 0.4 * np.sin(5.0 * theta + 1.3)
    return amplitude * np.sin(phase) * (0.6 + 0.4 * np.cos(2.0 * theta))


def smooth_union_grid(primitives, lo, hi, spacing, k, fold_wavelength=0.0, fold_amplitude=0.0):
    """Sample the smooth union of primitives on a regular grid.

    Each primitive is evaluated only in its own box (plus a margin where its contribution to
    the exponential smooth-min is still visible), so the cost follows the surface, not the
    grid volume.

    Returns:
        (volume (X, Y, Z) signed distance in metres, origin (3,)).
    """
    # Offset the grid by a fraction of a cell so no sample sits exactly on the surface:
    # marching cubes on exact zeros emits degenerate triangles and breaks watertightness.
    origin = np.asarray(lo, dtype=np.float64) + 0.37 * spacing
    shape = np.ceil((np.asarray(hi) - origin) / spacing).astype(int) + 1
    acc = np.zeros(shape, dtype=np.float64)       # sum of exp(-d_i / k)
    fold_acc = np.zeros(shape, dtype=np.float64)  # sum of exp(-d_i / k) * fold_i
    margin = 12.0 * k
    for prim in primitives:
        plo, phi = prim.bounds()
        i0 = np.maximum(np.floor((plo - margin - origin) / spacing).astype(int), 0)
        i1 = np.minimum(np.ceil((phi + margin - origin) / spacing).astype(int) + 1, shape)
        axes = [origin[d] + spacing * np.arange(i0[d], i1[d]) for d in range(3)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        e = np.exp(-prim.distance(pts) / k)
        box = tuple(slice(i0[d], i1[d]) for d in range(3))
        sub = tuple(i1 - i0)
        acc[box] += e.reshape(sub)
        if prim.folds and fold_amplitude > 0:
            fold_acc[box] += (e * fold_height(prim, pts, fold_wavelength, fold_amplitude)).reshape(sub)
    volume = -k * np.log(np.maximum(acc, 1e-300))
    if fold_amplitude > 0:
        volume -= fold_acc / np.maximum(acc, 1e-300)
    return volume, origin


def union_distance(primitives, points, k, fold_wavelength=0.0, fold_amplitude=0.0) -> np.ndarray:
    """The same field as `smooth_union_grid`, at arbitrary points (P, 3) -> (P,)."""
    d = primitive_distances(primitives, points)
    shift = d.min(axis=1, keepdims=True)  # log-sum-exp, shifted for stability
    e = np.exp(-(d - shift) / k)
    field = shift[:, 0] - k * np.log(e.sum(axis=1))
    if fold_amplitude > 0:
        folds = np.stack([fold_height(p, points, fold_wavelength, fold_amplitude) if p.folds
                          else np.zeros(len(points)) for p in primitives], axis=1)
        field -= (e * folds).sum(axis=1) / e.sum(axis=1)
    return field


def project_to_surface(primitives, points, k, fold_wavelength=0.0, fold_amplitude=0.0, steps=3, h=1e-4):
    """Move points (P, 3) onto the zero set by Newton steps along the field's gradient."""
    f = lambda p: union_distance(primitives, p, k, fold_wavelength, fold_amplitude)  # noqa: E731
    for _ in range(steps):
        d = f(points)
        grad = np.stack([(f(points + h * e) - f(points - h * e)) / (2 * h) for e in np.eye(3)], axis=1)
        points = points - (d / np.maximum(np.sum(grad * grad, axis=1), 1e-12))[:, None] * grad
    return points
