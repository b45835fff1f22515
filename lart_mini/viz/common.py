"""What the widgets and the stills share: the role colours, mesh checks, normals, spacing.

Dimensions: N vertices, F faces.
"""
from __future__ import annotations

import numpy as np

from data_gen.dataset import bbox_centre

#: Colours of the three roles, shared by widgets and stills.
COLOURS = {"driving": "#e39b5b", "target": "#8fb3e6", "output": "#7cc79a"}


def _float32(a) -> np.ndarray:
    # Plain float32 arrays: trimesh's TrackedArray or float64 trip traittypes warnings.
    return np.ascontiguousarray(np.asarray(a, dtype=np.float32))


def _bbox_centre(vertices) -> np.ndarray:
    return bbox_centre(np.asarray(vertices, dtype=np.float64))[0]  # (3,)


def _check_mesh(vertices, faces, what="mesh") -> tuple[np.ndarray, np.ndarray]:
    vertices, faces = np.asarray(vertices), np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"{what}: vertices must have shape (N, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"{what}: faces must have shape (F, 3), got {faces.shape}")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(f"{what}: face indices must lie in [0, {len(vertices)}), "
                         f"got [{faces.min()}, {faces.max()}]")
    return vertices, faces


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals, float32 (N, 3) (a mesh without normals renders dark)."""
    v = np.asarray(vertices, dtype=np.float64)
    tri = v[np.asarray(faces)]  # (F, 3, 3)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # (F, 3), length 2 x area
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, np.asarray(faces)[:, k], face_n)
    return _float32(n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12))


def _spacing(meshes) -> float:
    return max(float(np.ptp(np.asarray(m)[..., 0])) for m in meshes) + 0.25
