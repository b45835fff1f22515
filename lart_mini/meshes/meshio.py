"""Reading the learner's own meshes with trimesh: one file, or a folder of frames.

Formats: OBJ, PLY, GLB / glTF, OFF, STL. Vertex order is kept as in the file (trimesh's
`process=False`), so results line up with the user's mesh; STL alone, which stores no
shared vertices, has its coincident corners merged. What is done to a file is said:
scenes are merged into one mesh (MeshWarning), vertices no face uses are dropped
(MeshWarning), non-manifold edges are reported (MeshWarning); unreadable files, point
clouds and empty meshes raise InputError naming the file.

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


class Mesh(NamedTuple):
    """vertices: float32 array (N, 3) or (T, N, 3); faces: int64 array (F, 3)."""

    vertices: np.ndarray
    faces: np.ndarray


def _triangle_meshes(loaded, path: Path) -> list:
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        return [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]  # node transforms applied
    return [loaded] if isinstance(loaded, trimesh.Trimesh) else []


def load_mesh(path: str | Path) -> Mesh:
    """One triangle mesh from a file, vertices in the file's order and units.

    Raises:
        InputError: missing or unreadable file, unknown format, no triangles, bad values.
    """
    import trimesh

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
    return Mesh(vertices.astype(np.float32), faces)


def _natural_key(path: Path):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


def load_sequence(folder: str | Path) -> Mesh:
    """A sequence from a folder of frame files (sorted by name, numbers numerically).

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
    frames = [load_mesh(f) for f in files]
    first = frames[0]
    for f, m in zip(files, frames):
        if m.vertices.shape != first.vertices.shape:
            raise InputError(f"{f}: has {len(m.vertices)} vertices but {files[0].name} has "
                             f"{len(first.vertices)}; every frame must be the same mesh")
    return Mesh(np.stack([m.vertices for m in frames]), first.faces)
