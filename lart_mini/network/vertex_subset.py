"""Decoding part of the target in training: spread-out patches of vertices and the faces they hold.

The decoder is three quarters of a training step's arithmetic, and it runs once per target
vertex and frame. Decoding S of the N2 vertices costs about S / N2 of that; the losses then
see the subset only. The subset is a union of 1-rings (a random seed vertex and its mesh
neighbours), taken in random seed order until S vertices are chosen: the seeds are uniform
over the mesh, so the instance norms' surface-weighted statistics over the subset estimate
those over the whole surface, and every seed brings its whole fan of faces, so the edge
loss still sees complete local surface (faces whose three corners were all chosen) and the
Laplacian loss is taken where a vertex kept its whole 1-ring (its Laplacian coordinate is
then exactly the whole mesh's; at a subset's border it would not be). At inference nothing changes: every vertex is decoded.

Glossary: B batch, N vertices, F faces, S chosen vertices, Fs faces among them.
"""
from __future__ import annotations

import numpy as np
import torch

from .edges import directed_edges


def ring_subset(faces: np.ndarray, num_vertices: int, size: int,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """`size` vertices made of whole 1-rings around random seeds, and the faces among them.

    Args:
        faces: int array of shape (F, 3), indices into the N vertices.
        num_vertices: N.
        size: S, 1 <= S <= N; the last ring may be cut short to make exactly S.
        rng: numpy Generator (the only randomness).

    Returns:
        (vertices, faces): int64 arrays of shape (S,), distinct indices into the N vertices
        in the order chosen, and (Fs, 3), the faces whose three corners were all chosen,
        re-indexed into the S (0 <= index < S). Fs may be 0 for tiny S.
    """
    faces = np.asarray(faces, dtype=np.int64)
    if not 1 <= size <= num_vertices:
        raise ValueError(f"size must be in [1, {num_vertices}], got {size}")
    # Directed edges both ways -> each vertex's neighbours as a CSR (starts, neighbours).
    src, dst = directed_edges(faces)
    order = np.argsort(src, kind="stable")
    neighbours = dst[order]
    starts = np.searchsorted(src[order], np.arange(num_vertices + 1))
    slot = np.full(num_vertices, -1, dtype=np.int64)  # position in the subset, -1 if not chosen
    chosen: list[int] = []
    for seed in rng.permutation(num_vertices):
        if len(chosen) >= size:
            break
        for v in (seed, *neighbours[starts[seed]:starts[seed + 1]]):
            if slot[v] < 0 and len(chosen) < size:
                slot[v] = len(chosen)
                chosen.append(int(v))
    inside = (slot[faces] >= 0).all(axis=1)
    return np.asarray(chosen, dtype=np.int64), slot[faces[inside]]


def complete_rings(faces: np.ndarray, sub_faces: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """Which chosen vertices kept every face around them (their Laplacian is the whole mesh's).

    Args:
        faces: (F, 3), the whole mesh. sub_faces: (Fs, 3) into `chosen`. chosen: (S,).

    Returns:
        bool array of shape (S,).
    """
    full = np.bincount(faces.reshape(-1), minlength=int(faces.max()) + 1)[chosen]  # faces at each vertex
    kept = np.bincount(sub_faces.reshape(-1), minlength=len(chosen))
    return kept == full


def batch_subset(faces: torch.Tensor, num_vertices: int, size: int,
                 generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """`ring_subset` for every sample of a batch, faces padded to one count.

    Args:
        faces: LongTensor of shape (B, F, 3), each sample's faces.
        num_vertices: N, vertices per sample. size: S.
        generator: torch Generator; one draw from it seeds the numpy Generator, so a run
            that saves the torch generator's state resumes with the same subsets.

    Returns:
        (index, faces, complete): LongTensor of shape (B, S) into each sample's N vertices;
        LongTensor of shape (B, Fs, 3) into its S, where samples with fewer faces repeat
        their own faces cyclically to reach Fs (a repeated face counts twice in the edge
        loss's mean); BoolTensor of shape (B, S), the vertices whose whole 1-ring was
        chosen (`complete_rings`), where a Laplacian coordinate is the whole mesh's.
    """
    rng = np.random.default_rng(int(torch.randint(0, 2**62, (1,), generator=generator)))
    full = [f.cpu().numpy() for f in faces]
    picks = [ring_subset(f, num_vertices, size, rng) for f in full]
    count = max(1, max(len(f) for _, f in picks))
    padded = [np.resize(f, (count, 3)) if len(f) else np.zeros((count, 3), np.int64) for _, f in picks]
    complete = [complete_rings(f, sub, chosen) for f, (chosen, sub) in zip(full, picks)]
    index = torch.from_numpy(np.stack([v for v, _ in picks])).to(faces.device)
    return (index, torch.from_numpy(np.stack(padded)).to(faces.device),
            torch.from_numpy(np.stack(complete)).to(faces.device))


def gather_vertices(x: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Rows `index` of the vertex axis: (B, N, D) -> (B, S, D), or (B, T, N, D) -> (B, T, S, D).

    Args:
        x: FloatTensor of shape (B, N, D) or (B, T, N, D).
        index: LongTensor of shape (B, S).
    """
    if x.dim() == 3:
        return x.gather(1, index[..., None].expand(-1, -1, x.shape[-1]))
    B, T, _, D = x.shape
    return x.gather(2, index[:, None, :, None].expand(B, T, -1, D))
