"""Surface-quality metrics: face-normal error and edge-length distortion.

PMD measures where vertices are; these measure the surface they make: a prediction can
have a small PMD and still be crumpled (wrong normals) or stretched (wrong edge lengths).
Both are translation invariant and invariant to a common rigid motion of pred and gt.

Glossary:
    N vertices    F faces    E unique edges
"""
from __future__ import annotations

import torch

from ..network.edges import unique_edges

EPS = 1e-12  # guards divisions by the zero length of a degenerate face or edge


def _check_vertices(name: str, x: torch.Tensor) -> None:
    if x.dim() < 2 or x.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., N, 3), got {tuple(x.shape)}")


def _check_faces(faces: torch.Tensor, num_vertices: int) -> None:
    if faces.dim() != 2 or faces.shape[1] != 3 or faces.shape[0] == 0:
        raise ValueError(f"faces must have shape (F, 3) with F > 0, got {tuple(faces.shape)}")
    if faces.dtype.is_floating_point or faces.dtype == torch.bool:
        raise ValueError(f"faces must be an integer (Long) tensor, got {faces.dtype}")
    if int(faces.min()) < 0 or int(faces.max()) >= num_vertices:
        raise ValueError(f"faces must index vertices in [0, {num_vertices}), "
                         f"got indices in [{int(faces.min())}, {int(faces.max())}]")


def _check_pair(pred: torch.Tensor, gt: torch.Tensor, faces: torch.Tensor) -> None:
    _check_vertices("pred", pred)
    if pred.shape != gt.shape:
        raise ValueError(f"pred and gt must have one shape, got {tuple(pred.shape)} and {tuple(gt.shape)}")
    _check_faces(faces, pred.shape[-2])


def face_normals(vertices: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Unit normal of every face, oriented by the corner order (right-hand rule).

    Args:
        vertices: FloatTensor of shape (..., N, 3), any length unit.
        faces: LongTensor of shape (F, 3), indices into N.

    Returns:
        FloatTensor of shape (..., F, 3), unit length (dimensionless); a degenerate
        (zero-area) face gets the zero vector instead of NaN.
    """
    _check_vertices("vertices", vertices)
    _check_faces(faces, vertices.shape[-2])
    corners = vertices[..., faces, :]  # (..., F, 3 corners, 3 xyz)
    cross = torch.linalg.cross(corners[..., 1, :] - corners[..., 0, :],
                               corners[..., 2, :] - corners[..., 0, :], dim=-1)  # (..., F, 3)
    return cross / torch.linalg.vector_norm(cross, dim=-1, keepdim=True).clamp_min(EPS)


def normal_error_deg(pred: torch.Tensor, gt: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Mean over faces of the angle between predicted and ground-truth face normals.

    Args:
        pred: FloatTensor of shape (..., N, 3), in the vertex order of gt.
        gt: FloatTensor of the same shape.
        faces: LongTensor of shape (F, 3), shared by pred and gt.

    Returns:
        FloatTensor of shape (...), degrees in [0, 180]. A degenerate face counts as 0.
    """
    _check_pair(pred, gt, faces)
    n_pred, n_gt = face_normals(pred, faces), face_normals(gt, faces)  # (..., F, 3)
    # atan2(|a x b|, a . b) stays accurate near 0 and 180 degrees, where acos(a . b)
    # loses half its digits (its slope is infinite there) and needs clamping to [-1, 1].
    sin = torch.linalg.vector_norm(torch.linalg.cross(n_pred, n_gt, dim=-1), dim=-1)  # (..., F)
    cos = (n_pred * n_gt).sum(-1)  # (..., F)
    return torch.rad2deg(torch.atan2(sin, cos)).mean(-1)


def edge_distortion(pred: torch.Tensor, gt: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Mean over the unique edges of |len_pred / len_gt - 1|.

    Unique edges, so an interior edge (shared by two faces) weighs as much as a border
    one; losses.edge_loss instead sums per face. Scale-free: a mesh scaled by s scores |s - 1|.

    Args:
        pred: FloatTensor of shape (..., N, 3), in the vertex order of gt.
        gt: FloatTensor of the same shape, the reference edge lengths.
        faces: LongTensor of shape (F, 3), shared by pred and gt.

    Returns:
        FloatTensor of shape (...), dimensionless.
    """
    _check_pair(pred, gt, faces)
    edges = unique_edges(faces)  # (E, 2)

    def lengths(v: torch.Tensor) -> torch.Tensor:  # (..., N, 3) -> (..., E)
        return torch.linalg.vector_norm(v[..., edges[:, 0], :] - v[..., edges[:, 1], :], dim=-1)

    return (lengths(pred) / lengths(gt).clamp_min(EPS) - 1).abs().mean(-1)
