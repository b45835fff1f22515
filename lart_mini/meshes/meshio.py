"""Reading the learner's own meshes with trimesh: one file, or a folder of frames.

Formats: OBJ, PLY, GLB / glTF, OFF, STL. Vertex order is kept as in the file (trimesh's
`process=False`), so results line up with the user's mesh; STL alone, which stores no
shared vertices, has its coincident corners merged. What is done to a file is said:
scenes are merged into one mesh (MeshWarning), vertices no face uses are dropped
(MeshWarning), non-manifold edges are reported (MeshWarning), a mesh that looks Z-up is
turned Y-up (MeshWarning); unreadable files, point clouds and empty meshes raise
InputError naming the file.

Conventions: the model works in **Y up, facing +Z** (glTF's and SMPL's frame; left is +X).
Blender and many CAD tools use Z up, facing -Y; `up="z"` (or the "auto" detection) turns such
a mesh into the model's frame by (x, y, z) -> (x, z, -y), a rotation of -90 degrees about X,
which takes facing -Y to facing +Z. Units are handled later (`validate.scale_factor`).

Dimensions: T frames, N vertices, F faces.
"""
from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..network.edges import unique_edges
from .validate import InputError, MeshWarning, check_faces, check_points

SUFFIXES = (".obj", ".ply", ".glb", ".gltf", ".off", ".stl")
UP_AXES = ("auto", "y", "z")
# "auto" calls a mesh Z-up when it is this much taller along Z than along Y: an upright body
# is several times taller than it is deep, whichever way its arms point.
Z_UP_RATIO = 1.5


class Mesh(NamedTuple):
    """vertices: float32 array (N, 3) or (T, N, 3), Y up; faces: int64 array (F, 3);
    up: the file's own up axis, "y" or "z" (`from_y_up` turns results back into it)."""

    vertices: np.ndarray
    faces: np.ndarray
    up: str = "y"


def to_y_up(vertices: np.ndarray, up: str) -> np.ndarray:
    """Vertices (..., 3) of a mesh whose up axis is `up` ("y" or "z"), in the model's Y-up frame."""
    if up == "y":
        return vertices
    x, y, z = np.moveaxis(np.asarray(vertices), -1, 0)
    return np.stack([x, z, -y], axis=-1)  # Z up, facing -Y  ->  Y up, facing +Z


def from_y_up(vertices: np.ndarray, up: str) -> np.ndarray:
    """The inverse of `to_y_up`: Y-up vertices (..., 3) back in a frame whose up axis is `up`."""
    if up == "y":
        return vertices
    x, y, z = np.moveaxis(np.asarray(vertices), -1, 0)
    return np.stack([x, -z, y], axis=-1)


def detect_up(vertices: np.ndarray) -> str:
    """ "z" if the mesh (N, 3) is more than Z_UP_RATIO times taller along Z than along Y, else "y"."""
    extent = np.ptp(np.asarray(vertices).reshape(-1, 3), axis=0)
    return "z" if extent[2] > Z_UP_RATIO * extent[1] else "y"


def _triangle_meshes(loaded, path: Path) -> list:
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        return [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]  # node transforms applied
    return [loaded] if isinstance(loaded, trimesh.Trimesh) else []


def load_mesh(path: str | Path, up: str = "auto") -> Mesh:
    """One triangle mesh from a file, vertices in the file's order and units, turned Y up.

    Args:
        up: the file's up axis: "y" (kept as it is), "z" (turned Y up), or "auto": "z" when
            the mesh is much taller along Z than along Y (`detect_up`), said with a MeshWarning.

    Raises:
        InputError: missing or unreadable file, unknown format, no triangles, bad values,
            an unknown `up`.
    """
    import trimesh

    if up not in UP_AXES:
        raise InputError(f"up must be one of {', '.join(UP_AXES)}, got {up!r}")
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if path.suffix.lower() not in SUFFIXES:
        raise InputError(f"{path}: unsupported format {path.suffix!r}; expected one of {', '.join(SUFFIXES)}")
    try:
        loaded = trimesh.load(path, process=False)
    except Exception as err:  # trimesh raises many kinds for a corrupt file
        raise InputError(f"{path}: cannot read it as {path.suffix.lower()[1:].upper()} "
                         f"({type(err).__name__}: {str(err)[:200]})") from None
    meshes = [m for m in _triangle_meshes(loaded, path) if len(m.faces)]
    if path.suffix.lower() == ".stl":  # STL stores every triangle's corners apart: share them
        for m in meshes:
            m.merge_vertices()
    if not meshes:
        raise InputError(f"{path}: holds no triangle mesh (a point cloud, lines or an empty scene?)")
    if len(meshes) > 1:
        warnings.warn(f"{path}: merged {len(meshes)} meshes of the scene into one", MeshWarning, stacklevel=2)
        mesh = trimesh.util.concatenate(meshes)
    else:
        mesh = meshes[0]
    vertices = check_points(np.asarray(mesh.vertices, dtype=np.float64), f"{path} vertices").numpy()
    faces = check_faces(np.asarray(mesh.faces), len(vertices), f"{path} faces")
    used = np.unique(faces)
    if len(used) < len(vertices):
        warnings.warn(f"{path}: dropped {len(vertices) - len(used)} vertices that no face uses",
                      MeshWarning, stacklevel=2)
        remap = np.full(len(vertices), -1)
        remap[used] = np.arange(len(used))
        vertices, faces = vertices[used], remap[faces]
        check_points(vertices, f"{path} vertices")
    _, counts = unique_edges(faces, return_counts=True)
    if (counts > 2).any():
        warnings.warn(f"{path}: {int((counts > 2).sum())} non-manifold edges (shared by more than two "
                      "triangles); the model will run, but the edge loss and normals may be odd there",
                      MeshWarning, stacklevel=2)
    if up == "auto":
        up = detect_up(vertices)
        if up == "z":
            extent = np.ptp(vertices, axis=0)
            warnings.warn(f"{path}: looks Z-up ({extent[2] / extent[1]:.1f} times taller along Z than along Y); "
                          "turned to the model's Y-up frame, (x, y, z) -> (x, z, -y). Pass up='y' "
                          "(--up y) to keep it as it is", MeshWarning, stacklevel=2)
    return Mesh(to_y_up(vertices, up).astype(np.float32), faces, up)


def _natural_key(path: Path):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


def load_sequence(folder: str | Path, up: str = "auto") -> Mesh:
    """A sequence from a folder of frame files (sorted by name, numbers numerically).

    Args:
        up: as `load_mesh`; "auto" decides on the first frame, and every frame is turned alike.

    Returns:
        Mesh with vertices (T, N, 3) and the first frame's faces.

    Raises:
        InputError: no frames, or frames that do not share the same vertices.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder of frames")
    files = sorted((p for p in folder.iterdir() if p.suffix.lower() in SUFFIXES), key=_natural_key)
    if not files:
        raise InputError(f"{folder}: no mesh files ({', '.join(SUFFIXES)})")
    first = load_mesh(files[0], up)
    frames = [first] + [load_mesh(f, first.up) for f in files[1:]]
    for f, m in zip(files, frames):
        if m.vertices.shape != first.vertices.shape:
            raise InputError(f"{f}: has {len(m.vertices)} vertices but {files[0].name} has "
                             f"{len(first.vertices)}; every frame must be the same mesh")
    return Mesh(np.stack([m.vertices for m in frames]), first.faces, first.up)
