"""Templates: a rest mesh with its skeleton and skinning weights, built once and cached.

Dimensions: N vertices, F faces, J joints.
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .atomic import atomic_open
from .sdf import owner_softmax, primitive_distances, project_to_surface, smooth_union_grid
from .skeleton import Skeleton

if TYPE_CHECKING:  # the meshing libraries load only when a template is built, not on import
    import trimesh

#: Bump when meshing or weighting changes, so stale caches are rebuilt, not reused.
TEMPLATE_VERSION = 3
#: Relaxation rounds after decimation, and the triangle quality they mend (see `_relax`).
RELAX_ROUNDS = 20
SLIVER_QUALITY = 0.2
#: Skinning weights under this are dropped (then rows renormalised), so vertices far from
#: a joint are bound to one bone exactly and move rigidly with it.
WEIGHT_FLOOR = 0.02
#: Exponential smooth-min radius of the body's union, metres: the fillet at each joint.
UNION_K = 0.012


@dataclass(frozen=True)
class Resolution:
    """How to mesh a template: exact vertex count, grid spacing (m), skinning softness (m).

    `skin_smoothing` is the number of surface diffusion steps applied to the weights of a
    reference template; other templates copy the reference's weights (closest point), so
    a shape and pose mean the same body at every resolution.
    """

    vertices: int
    spacing: float
    skin_tau: float = 0.01
    skin_smoothing: int = 30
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
        import trimesh
        return trimesh.Trimesh(self.vertices, self.faces, process=False).edges_unique


def cache_dir() -> Path:
    """Where built templates are kept: $LART_MINI_CACHE, else ~/.cache/lart_mini."""
    return Path(os.environ.get("LART_MINI_CACHE", Path.home() / ".cache" / "lart_mini"))


def _mesh_exact(volume, origin, spacing, num_vertices) -> trimesh.Trimesh:
    import fast_simplification
    import trimesh
    from skimage.measure import marching_cubes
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


def _relax(mesh: trimesh.Trimesh, primitives, res: Resolution) -> trimesh.Trimesh:
    """Mend sliver triangles without changing the surface or the topology.

    Quadric decimation leaves slivers (areas down to 1e-12 m^2) whose near-zero edges would
    make edge-length ratios, and so the edge loss, blow up. Each round moves the vertices
    of poorly shaped triangles halfway to their neighbours' mean and projects them back
    onto the body's implicit surface. Other vertices stay put: smoothing everything would
    slide the vertices off the finger and toe tips and shrink the bounding box, which the
    centring of every mesh depends on.
    """
    import trimesh
    v = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    laplacian = trimesh.smoothing.laplacian_calculation(mesh, equal_weight=True)
    for _ in range(RELAX_ROUNDS):
        tri = v[faces]
        edges = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2)
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        # 4 area / (sqrt 3 longest^2) is 1 for an equilateral triangle, 0 for a sliver
        bad = 4 * area / (np.sqrt(3) * edges.max(axis=1) ** 2) < SLIVER_QUALITY
        move = np.unique(faces[bad])
        if len(move) == 0:
            break
        v[move] = 0.5 * v[move] + 0.5 * (laplacian @ v)[move]
        v[move] = project_to_surface(primitives, v[move], UNION_K, res.fold_wavelength, res.fold_amplitude)
    return trimesh.Trimesh(v, faces, process=False)


def _sparsify(w: np.ndarray) -> np.ndarray:
    w = np.where(w < WEIGHT_FLOOR, 0.0, w)
    return w / w.sum(axis=1, keepdims=True)


def skinning_weights(mesh: trimesh.Trimesh, primitives, num_joints, tau, smoothing) -> np.ndarray:
    """Smooth skinning weights (N, J), sparse, rows summing to 1.

    Start from the primitives' soft partition, then diffuse along the surface: a blend that
    spreads over the surface (not through space) widens the bend zone at the shoulders and
    hips, which keeps LBS from pinching the armpit and groin, and never leaks across the
    gap between the thighs.
    """
    import trimesh
    owners = np.array([p.owner for p in primitives])
    w = owner_softmax(primitive_distances(primitives, mesh.vertices), owners, num_joints, tau)
    laplacian = trimesh.smoothing.laplacian_calculation(mesh, equal_weight=False)
    for _ in range(smoothing):
        w = laplacian @ w
    return _sparsify(w)


def transfer_weights(reference: "Template", vertices: np.ndarray) -> np.ndarray:
    """Weights (N, J) at points near the reference surface: barycentric at the closest point."""
    import trimesh
    ref = trimesh.Trimesh(reference.vertices, reference.faces, process=False)
    closest, _, tri = trimesh.proximity.closest_point(ref, vertices)
    bary = trimesh.triangles.points_to_barycentric(ref.triangles[tri], closest)
    return _sparsify(np.einsum("pk,pkj->pj", bary, reference.weights[reference.faces[tri]]))


def build_template(name: str, skeleton: Skeleton, primitives, res: Resolution,
                   reference: Template | None = None) -> Template:
    """Mesh, weight and cache a template on disk; cheap after the first call.

    In a process, each domain's template function (e.g. `humanoid`) memoises its result, so
    this runs once per template and process.

    Weights are computed on this mesh if `reference` is None, else copied from it.
    """
    key = hashlib.sha256(repr((
        TEMPLATE_VERSION, UNION_K, WEIGHT_FLOOR, res, primitives, skeleton.rest_joints.tolist(),
        None if reference is None else reference.name,
    )).encode()).hexdigest()[:16]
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
        mesh = _relax(mesh, primitives, res)
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        if reference is None:
            weights = skinning_weights(mesh, primitives, skeleton.num_joints, res.skin_tau, res.skin_smoothing)
        else:
            weights = transfer_weights(reference, vertices)
        _save_atomic(path, vertices=vertices, faces=faces, weights=weights)
    return Template(name, vertices, faces, weights, skeleton)


def _save_atomic(path: Path, **arrays) -> None:
    with atomic_open(path) as fh:
        np.savez(fh, **arrays)
