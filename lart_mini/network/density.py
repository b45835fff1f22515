"""Surface weights: each vertex's share of the surface, so statistics over a mesh are surface integrals.

Instance norm (encoder, SPAdaIN) averages over vertices. A plain vertex average lets the
meshing decide every feature: a target whose hands and head are subdivided twice (real
character meshes are dense there) has most of its vertices in a few percent of its surface,
and the shipped model's error went from 8.84 to 54.83 x 1e-4 on exactly the same bodies.
Weighting each vertex by the area it stands for makes a mean over vertices an estimate of
the mean over the surface, whatever the density.

The model's inputs are points (NPT's interface: no faces), so the area is estimated from
the points themselves: a vertex's share is proportional to the mean squared distance to its
k nearest neighbours (the area of the disc they cover, up to a constant). Uniform
re-meshing leaves the weights' shape unchanged; a region 4x denser gets 4x more vertices
of a quarter the weight each. `vertex_areas` gives the exact share from faces, for checks.

Glossary: N vertices, k neighbours.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import torch
from scipy.spatial import cKDTree

NEIGHBOURS = 8


@torch.no_grad()
def surface_weights(xyz: torch.Tensor, k: int = NEIGHBOURS) -> torch.Tensor:
    """Each vertex's estimated share of its mesh's surface, from the points alone.

    A measure, not a feature: no gradient flows through it. Order-equivariant (a permuted
    input gives the permuted weights) and invariant to translation and uniform scale.

    Args:
        xyz: FloatTensor of shape (..., N, 3), metres.
        k: neighbours in the spacing estimate (fewer when N <= k).

    Returns:
        FloatTensor of shape (..., N, 1), non-negative, summing to 1 over N, on xyz's device.
    """
    *lead, N, _ = xyz.shape
    k = min(k, N - 1)
    if k < 1:
        return torch.ones(*lead, N, 1, dtype=xyz.dtype, device=xyz.device)
    # A k-d tree on the CPU: O(N log N), where torch's all-pairs distances would be O(N^2)
    # (47 M pairs at SMPL size); the weights need no gradient.
    points = xyz.detach().reshape(-1, N, 3).cpu().double().numpy()
    threads = torch.get_num_threads()

    def spacing(p: np.ndarray, workers: int) -> np.ndarray:  # (N,): mean squared distance to the k nearest
        dist, _ = cKDTree(p).query(p, k=k + 1, workers=workers)  # column 0 is the point itself
        return np.square(dist[:, 1:]).mean(axis=1)

    if len(points) == 1 or threads == 1:
        out = np.stack([spacing(p, threads) for p in points])
    else:
        # One mesh per thread, each queried by one worker: the tree's build is serial, and
        # SciPy splits a query of a few thousand points poorly (9 SMPL-sized frames, 2-core
        # EPYC: 8.5 ms a frame with both workers on each mesh, 5.6 this way). The distances
        # are exact, so the weights are the same whichever thread computes them.
        with ThreadPoolExecutor(min(threads, len(points))) as pool:
            out = np.stack(list(pool.map(spacing, points, [1] * len(points))))
    # Coincident points (spacing 0) would get no weight at all: floor at a tiny share.
    out = np.maximum(out, 1e-12 * out.max(axis=1, keepdims=True) + 1e-30)
    out /= out.sum(axis=1, keepdims=True)
    return torch.from_numpy(out).to(device=xyz.device, dtype=xyz.dtype).reshape(*lead, N, 1)


def vertex_areas(xyz: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Exact surface shares from faces: a third of every incident face's area, normalised to sum 1.

    Args:
        xyz: FloatTensor of shape (N, 3), metres. faces: LongTensor of shape (F, 3).

    Returns:
        FloatTensor of shape (N, 1), summing to 1.
    """
    a, b, c = (xyz[faces[:, i]] for i in range(3))
    area = torch.linalg.cross(b - a, c - a).norm(dim=-1) / 2  # (F,)
    shares = torch.zeros(xyz.shape[0], dtype=xyz.dtype, device=xyz.device)
    shares.index_add_(0, faces.reshape(-1), (area / 3).repeat_interleave(3))
    return (shares / shares.sum())[:, None]
