"""Templates: a rest mesh with its skeleton and skinning weights, built once and cached.

Dimensions: N vertices, F faces, J joints.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import fast_simplification
import numpy as np
import trimesh
from skimage.measure import marching_cubes

from .sdf import owner_softmax, primitive_distances, smooth_union_grid
from .skeleton import Skeleton

#: Bump when meshing or weighting changes, so stale caches are rebuilt, not reused.
TEMPLATE_VERSION = 1
#: Skinning weights under this are dropped (then rows renormalised), so vertices far from
#: a joint are bound to one bone exactly and move rigidly with it.
WEIGHT_FLOOR = 0.02
#: Exponential smooth-min radius of the body's union, metres: the fillet at each joint.
UNION_K = 0.012


@dataclass(frozen=True)
class Resolution:
    """How to mesh a template: exact vertex count, grid spacing (m), skinning softness (m)."""

    vertices: int
    spacing: float
    skin_tau: float
    fold_wavelength: float = 0.0
    fold_amplitude: float = 0.0


@dataclass(frozen=True)
class Template:
    """A rest mesh bound to a skeleton.

    Attributes:
        name: e.g. "humanoid-small".
        vertices: float64 array of shape (N, 3), rest pose of the mean shape, metres.
        faces: int64 array of shape (F, 3), outward-facing triangles.
        weights: float64 array of shape (N, J), skinning weights, rows sum to 1.
        skeleton: the joint tree and rest joints (J, 3).
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    weights: np.ndarray
    skeleton: Skeleton

    @property
    def num_vertices(self) -> int:
        return len(self.vertices)

    def edges(self) -> np.ndarray:
        """Unique undirected edges, int64 array of shape (E, 2)."""
        return trimesh.Trimesh(self.vertices, self.faces, process=False).edges_unique


def cache_dir() -> Path:
    """Where built templates are kept: $LART_MINI_CACHE, else ~/.cache/lart_mini."""
    return Path(os.environ.get("LART_MINI_CACHE", Path.home() / ".cache" / "lart_mini"))


def _mesh_exact(volume, origin, spacing, num_vertices) -> trimesh.Trimesh:
    verts, faces, _, _ = marching_cubes(volume, level=0.0, spacing=(spacing,) * 3)
    mesh = trimesh.Trimesh(verts + origin, faces)  # process=True merges duplicate vertices
    parts = mesh.split(only_watertight=False)
    mesh = max(parts, key=lambda m: len(m.faces))  # drop specks the grid may catch
    if mesh.volume < 0:
        mesh.invert()
    if len(mesh.vertices) <= num_vertices:
        raise RuntimeError(
            f"marching cubes gave {len(mesh.vertices)} vertices, need more than {num_vertices}: "
            "use a finer grid spacing"
        )
    # A closed genus-0 triangle mesh has F = 2V - 4; the decimator stops near its face
    # target, so correct the target from what it returned until the count is exact.
    target = 2 * num_vertices - 4
    for _ in range(12):
        v, f = fast_simplification.simplify(mesh.vertices, mesh.faces, target_count=target)
        if len(v) == num_vertices:
            break
        target += 2 * (num_vertices - len(v))
    out = trimesh.Trimesh(v, f, process=False)
    if len(v) != num_vertices or not out.is_watertight or out.euler_number != 2:
        raise RuntimeError(
            f"decimation gave {len(v)} vertices (wanted {num_vertices}), watertight="
            f"{out.is_watertight}, euler={out.euler_number}"
        )
    return out


def skinning_weights(vertices, primitives, num_joints, tau) -> np.ndarray:
    """Smooth skinning weights (N, J) from the primitives' distances, sparse and normalised."""
    owners = np.array([p.owner for p in primitives])
    w = owner_softmax(primitive_distances(primitives, vertices), owners, num_joints, tau)
    w[w < WEIGHT_FLOOR] = 0.0
    return w / w.sum(axis=1, keepdims=True)


def build_template(name: str, skeleton: Skeleton, primitives, res: Resolution) -> Template:
    """Mesh, weight and cache a template (see module docstring); cheap after the first call."""
    key = hashlib.sha256(
        repr((TEMPLATE_VERSION, UNION_K, WEIGHT_FLOOR, res, primitives, skeleton.rest_joints.tolist())).encode()
    ).hexdigest()[:16]
    if (name, key) in _MEMORY:
        return _MEMORY[(name, key)]
    path = cache_dir() / f"{name}-{key}.npz"
    if path.exists():
        with np.load(path) as data:
            vertices, faces, weights = data["vertices"], data["faces"], data["weights"]
    else:
        lo = np.min([p.bounds()[0] for p in primitives], axis=0) - 4 * res.spacing
        hi = np.max([p.bounds()[1] for p in primitives], axis=0) + 4 * res.spacing
        volume, origin = smooth_union_grid(
            primitives, lo, hi, res.spacing, UNION_K, res.fold_wavelength, res.fold_amplitude
        )
        mesh = _mesh_exact(volume, origin, res.spacing, res.vertices)
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        weights = skinning_weights(vertices, primitives, skeleton.num_joints, res.skin_tau)
        _save_atomic(path, vertices=vertices, faces=faces, weights=weights)
    template = Template(name, vertices, faces, weights, skeleton)
    _MEMORY[(name, key)] = template
    return template


_MEMORY: dict = {}


def _save_atomic(path: Path, **arrays) -> None:
    """Write an npz next to its destination, then rename, so a crash never leaves half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
