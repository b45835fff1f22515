"""A triangle mesh's edges, the two ways the package needs them.

Directed edges (every face's three edges, each both ways) give each vertex its neighbours
with repetition, one entry per face it shares with them: the uniform Laplacian and the
training subsets' 1-rings are sums over them. Unique edges (each undirected edge once)
are what a per-edge measure averages over and what a manifold check counts.

Glossary: B batch, F faces, E unique edges.
"""
from __future__ import annotations

import numpy as np
import torch

# Face corners (0, 1, 2): edges 0->1, 1->2, 2->0, then the same reversed.
_SOURCE = [0, 1, 2, 1, 2, 0]
_DESTINATION = [1, 2, 0, 0, 1, 2]


def directed_edges(faces):
    """Every face's edges in both directions.

    Args:
        faces: int array or LongTensor of shape (F, 3) or (B, F, 3).

    Returns:
        (src, dst), of faces' type, each of shape (6F,) or (B, 6F): edge e runs from vertex
        src[e] to dst[e]. An interior edge appears twice each way (once per face).
    """
    if faces.shape[-1] != 3 or faces.ndim not in (2, 3):
        raise ValueError(f"faces must have shape (F, 3) or (B, F, 3), got {tuple(faces.shape)}")
    lead = faces.shape[:-2]
    return (faces[..., _SOURCE].reshape(*lead, -1), faces[..., _DESTINATION].reshape(*lead, -1))


def unique_edges(faces: torch.Tensor | np.ndarray, return_counts: bool = False):
    """Each undirected edge of a triangle mesh once.

    Args:
        faces: LongTensor or int array of shape (F, 3).
        return_counts: also return how many faces hold each edge (2 inside a closed
            manifold, 1 on a border, more where the mesh is non-manifold).

    Returns:
        LongTensor of shape (E, 2), each row (i, j) with i < j, rows sorted; with
        return_counts, (edges, counts of shape (E,)).
    """
    faces = torch.as_tensor(faces)
    edges = faces[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)  # (3F, 2): interior edges twice
    # Sorting the endpoints makes (i, j) and (j, i) one row, so torch.unique merges the twins.
    return torch.unique(edges.sort(dim=1).values, dim=0, return_counts=return_counts)
