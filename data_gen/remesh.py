"""Remeshing with exact ground truth: local 1-to-4 midpoint subdivision (red-green refinement).

A new vertex is the midpoint of two existing ones, a linear operation, so applying the same
subdivision to a target and to its ground-truth sequence gives a new body whose ground truth
is still exact (ground truth defined as that same midpoint in every frame). Midpoints lie in
the bounding box, so a centred mesh stays centred. Original vertices keep their indices.

Dimensions: N vertices, F faces, E new vertices (split edges), T frames, K centres.
"""
from __future__ import annotations

import numpy as np

from .skeleton import Skeleton

#: Children of a face (a, b, c) with split-edge midpoints m0 on ab, m1 on bc, m2 on ca, by
#: the number of split edges, after rotating the face so that the split edge is ab (1) or
#: the unsplit edge is ca (2). Every child keeps the parent's winding and lies in its plane.
_CHILDREN = {
    0: (("a", "b", "c"),),
    1: (("a", "m0", "c"), ("m0", "b", "c")),
    2: (("m0", "b", "m1"), ("a", "m0", "m1"), ("a", "m1", "c")),
    3: (("a", "m0", "m2"), ("m0", "b", "m1"), ("m2", "m1", "c"), ("m0", "m1", "m2")),
}


def _refine(faces: np.ndarray, face_mask: np.ndarray, num_vertices: int):
    """Topology of `subdivide`: (new_faces (F', 3), parents (E, 2), origin (F',) parent face index)."""
    faces = np.asarray(faces, dtype=np.int64)
    face_mask = np.asarray(face_mask, dtype=bool)
    if face_mask.shape != (len(faces),):
        raise ValueError(f"face_mask must have shape ({len(faces)},), got {face_mask.shape}")
    # Edge k of a face runs from corner k to corner k + 1; undirected edges are shared by
    # both neighbours, so one midpoint per edge keeps the mesh watertight.
    ends = np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1)                  # (F, 3, 2)
    edges, edge_of = np.unique(np.sort(ends, axis=-1).reshape(-1, 2), axis=0, return_inverse=True)
    edge_of = edge_of.reshape(-1, 3)                                               # (F, 3)
    split = np.zeros(len(edges), dtype=bool)
    split[edge_of[face_mask].ravel()] = True
    new_index = np.full(len(edges), -1, dtype=np.int64)
    new_index[split] = num_vertices + np.arange(split.sum())
    s, mid = split[edge_of], new_index[edge_of]                                    # (F, 3) each
    count = s.sum(axis=1)
    # Rotate each face so one canonical child pattern per count applies (vectorised).
    r = np.zeros(len(faces), dtype=np.int64)
    r[count == 1] = np.argmax(s[count == 1], axis=1)
    r[count == 2] = (np.argmin(s[count == 2], axis=1) + 1) % 3
    idx = (r[:, None] + np.arange(3)) % 3
    v, m = np.take_along_axis(faces, idx, axis=1), np.take_along_axis(mid, idx, axis=1)
    corners = {"a": v[:, 0], "b": v[:, 1], "c": v[:, 2], "m0": m[:, 0], "m1": m[:, 1], "m2": m[:, 2]}
    out, origin = [], []
    for k, children in _CHILDREN.items():
        sel = np.flatnonzero(count == k)
        for child in children:
            out.append(np.stack([corners[name][sel] for name in child], axis=1))
            origin.append(sel)
    out, origin = np.concatenate(out), np.concatenate(origin)
    order = np.argsort(origin, kind="stable")  # children of one face together, in face order
    return out[order], edges[split], origin[order]


def subdivide(vertices: np.ndarray, faces: np.ndarray, face_mask: np.ndarray):
    """Split every masked face into 4 by its edge midpoints, closing the mesh with green splits.

    A face that is not masked but has 1, 2 or 3 of its edges split (by masked neighbours) is
    split into 2, 3 or 4 triangles, so there are no T-junctions: a watertight input stays
    watertight and consistently wound. Surface area is unchanged (children tile the parent).

    Args:
        vertices: float array (..., N, 3), metres; leading axes (e.g. T frames) share topology.
        faces: int array (F, 3).
        face_mask: bool array (F,), the faces to split 1-to-4.

    Returns:
        new_vertices (..., N + E, 3): the N originals first (same indices), then midpoints;
        new_faces (F', 3) int64; parents (E, 2) int64: new vertex N + k is the midpoint of
        vertices parents[k] in every leading index (frame).
    """
    vertices = np.asarray(vertices)
    new_faces, parents, _ = _refine(faces, face_mask, vertices.shape[-2])
    mids = (vertices[..., parents[:, 0], :] + vertices[..., parents[:, 1], :]) / 2
    return np.concatenate([vertices, mids], axis=-2), new_faces, parents


def local_subdivision_mask(rest_vertices: np.ndarray, faces: np.ndarray, centres: np.ndarray,
                           radius: float) -> np.ndarray:
    """(F,) bool: faces whose centroid lies within `radius` metres of any of `centres` (K, 3)."""
    centroids = np.asarray(rest_vertices)[np.asarray(faces)].mean(axis=1)                 # (F, 3)
    d2 = ((centroids[:, None, :] - np.asarray(centres, dtype=np.float64)[None]) ** 2).sum(-1)  # (F, K)
    return d2.min(axis=1) <= radius ** 2


def extremity_mask(rest_vertices: np.ndarray, faces: np.ndarray, skeleton: Skeleton, joint_names: tuple[str, ...],
                   radius: float) -> np.ndarray:
    """(F,) bool: faces within `radius` metres of the rest joints `joint_names` (a body's hands, head, feet) at rest.

    Centres are the skeleton's rest joints, so `rest_vertices` (N, 3) must be in the same
    frame (the body's `shaped_rest(template, shape)`, template order, uncentred). A triplet's
    target faces keep the template's face order (only vertex labels are shuffled), so a mask
    made on the template's faces applies to `Triplet.target_faces` as is, at rest or posed.
    """
    centres = skeleton.rest_joints[[skeleton.names.index(n) for n in joint_names]]
    return local_subdivision_mask(rest_vertices, faces, centres, radius)


def densify_target(target: np.ndarray, ground_truth: np.ndarray, faces: np.ndarray, masks):
    """Subdivide a target (N2, 3) and its ground truth (T, N2, 3) together, once per mask.

    `masks` is a list of (F,) bool over the ORIGINAL faces, applied in sequence: after each
    pass a child face inherits its original face's mask, so [m, m] splits the faces of m twice.

    Returns:
        target' (N', 3), ground_truth' (T, N', 3), faces' (F', 3) and n_original = N2: the
        original vertices are the first N2 (error is to be taken on them only).
    """
    target, ground_truth = np.asarray(target), np.asarray(ground_truth)
    n_original = target.shape[0]
    stacked = np.concatenate([target[None], ground_truth], axis=0)  # one linear op on both
    origin = np.arange(len(faces))                                   # current face -> original face
    for mask in masks:
        mask = np.asarray(mask, dtype=bool)
        new_faces, parents, parent_face = _refine(faces, mask[origin], stacked.shape[-2])
        mids = (stacked[:, parents[:, 0]] + stacked[:, parents[:, 1]]) / 2
        stacked, faces, origin = np.concatenate([stacked, mids], axis=1), new_faces, origin[parent_face]
    return stacked[0], stacked[1:], np.asarray(faces, dtype=np.int64), n_original
