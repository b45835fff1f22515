"""Training losses (paper eq. 3-4; NPT; 3D-CODED; LIMP) and the PMD metric (NPT).

All coordinates are in metres, so squared errors are in m^2.

Glossary:
    B  batch    T  frames    N vertices    F faces    S sampled vertices
"""

from __future__ import annotations

import torch

from .edges import directed_edges


def _check_xyz(name: str, x: torch.Tensor, min_dims: int = 2) -> None:
    if x.dim() < min_dims or x.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., N, 3), got {tuple(x.shape)}")


def reconstruction_loss(pred: torch.Tensor, gt: torch.Tensor) -> torch.Tensor:
    """Mean squared vertex error, averaged over every coordinate (NPT's training loss).

    Args:
        pred: FloatTensor of shape (..., N, 3), metres.
        gt: FloatTensor of the same shape, metres.

    Returns:
        Scalar FloatTensor, m^2.
    """
    _check_xyz("pred", pred)
    if pred.shape != gt.shape:
        raise ValueError(f"pred and gt must have one shape, got {tuple(pred.shape)} and "
                         f"{tuple(gt.shape)}")
    return (pred - gt).square().mean()


def edge_loss(pred: torch.Tensor, target: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Edge-length ratio loss (NPT, from 3D-CODED): keep the target's edge lengths.

    For every face, sum over its 3 edges ``|len_pred / len_target - 1|``, then average over
    faces (and batch and frames). Scale-free, so it penalises stretching, not size.

    Args:
        pred: FloatTensor of shape (B, N, 3) or (B, T, N, 3), the decoded meshes (metres).
        target: FloatTensor of shape (B, N, 3), the target mesh whose edges are the reference.
        faces: LongTensor of shape (F, 3) shared by the batch, or (B, F, 3) per sample
            (our data re-indexes faces per sample after shuffling vertices).

    Returns:
        Scalar FloatTensor (dimensionless).
    """
    if pred.dim() not in (3, 4) or pred.shape[-1] != 3:
        raise ValueError(f"pred must have shape (B, N, 3) or (B, T, N, 3), got {tuple(pred.shape)}")
    B, N = pred.shape[0], pred.shape[-2]
    if target.shape != (B, N, 3):
        raise ValueError(f"target must have shape (B, N, 3) = {(B, N, 3)}, "
                         f"got {tuple(target.shape)}")
    faces = _batched_faces(faces, B)
    pred4 = pred if pred.dim() == 4 else pred[:, None]  # (B, T, N, 3)
    len_pred = torch.linalg.vector_norm(_face_edges(pred4, faces), dim=-1)  # (B, T, F, 3)
    # Clamp guards against degenerate (zero-length) edges in the target mesh.
    len_target = torch.linalg.vector_norm(_face_edges(target[:, None], faces), dim=-1).clamp_min(1e-12)  # (B, 1, F, 3)
    return (len_pred / len_target - 1).abs().sum(-1).mean()


def _batched_faces(faces: torch.Tensor, batch: int) -> torch.Tensor:
    """Faces (F, 3) shared by the batch or (B, F, 3) per sample -> (B, F, 3); ValueError otherwise."""
    if faces.dim() == 2:
        faces = faces[None].expand(batch, -1, -1)
    if faces.dim() != 3 or faces.shape[0] != batch or faces.shape[2] != 3:
        raise ValueError(f"faces must have shape (F, 3) or (B, F, 3), got {tuple(faces.shape)}")
    return faces


def _face_edges(verts: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Every face's edges 0-1, 1-2, 2-0 as vectors: verts (B, T, N, 3), faces (B, F, 3) -> (B, T, F, 3, 3)."""
    B, T = verts.shape[:2]
    idx = faces.reshape(B, 1, -1, 1).expand(B, T, -1, 3)  # (B, T, F*3, 3)
    corners = verts.gather(2, idx).view(B, T, -1, 3, 3)  # (B, T, F, corner, xyz)
    return corners - corners.roll(-1, dims=3)


def edge_vector_loss(pred: torch.Tensor, gt: torch.Tensor, reference: torch.Tensor,
                     faces: torch.Tensor) -> torch.Tensor:
    """Squared error of every face edge as a vector, over its reference length squared.

    PMD weights a wrong turn of a piece of surface by how far it moves the vertices: a limb
    swung wrongly moves them far, a limb twisted about its own bone barely (an arm is about 4
    cm thick), so a model trained on PMD alone leaves the arms twisted (benchmarks/where_errors.md:
    17-21 degrees with the best setting, most of it twist) and their normals wrong. An edge
    turned by a small angle a is off by up to a times its length: divided by that length, the
    term counts a turn by its angle, blind to where the mesh stands. On a tube 0.04 as thick as
    long, a twist of 0.1 rad scores 0.41 of a swing by as much (its edges along the bone do not
    turn), where PMD gives it 0.015 (tests/test_losses.py).

    Args:
        pred: FloatTensor of shape (B, T, N, 3), metres.
        gt: FloatTensor of the same shape, metres.
        reference: FloatTensor of shape (B, N, 3): the mesh whose edge lengths normalise (the target).
        faces: LongTensor of shape (F, 3) shared by the batch, or (B, F, 3) per sample.

    Returns:
        Scalar FloatTensor (radians squared, roughly: mean over batch, frames, faces and their 3 edges).
    """
    if pred.dim() != 4 or pred.shape[-1] != 3 or pred.shape != gt.shape:
        raise ValueError(f"pred and gt must have one shape (B, T, N, 3), got {tuple(pred.shape)} "
                         f"and {tuple(gt.shape)}")
    B, T, N, _ = pred.shape
    if reference.shape != (B, N, 3):
        raise ValueError(f"reference must have shape (B, N, 3) = {(B, N, 3)}, got {tuple(reference.shape)}")
    faces = _batched_faces(faces, B)
    length2 = _face_edges(reference[:, None], faces).square().sum(-1).clamp_min(1e-12)  # (B, 1, F, 3)
    return ((_face_edges(pred, faces) - _face_edges(gt, faces)).square().sum(-1) / length2).mean()


def _pairwise_distances(x: torch.Tensor) -> torch.Tensor:
    """Euclidean distance matrix with a zero (not NaN) gradient at zero distance.

    Args:
        x: FloatTensor of shape (B, S, 3).

    Returns:
        FloatTensor of shape (B, S, S).
    """
    sq = (x[:, :, None] - x[:, None]).square().sum(-1)  # (B, S, S)
    positive = sq > 0
    # sqrt'(0) is infinite: take the root only where it is safe, 0 elsewhere.
    root = sq.where(positive, torch.ones_like(sq)).sqrt()  # (B, S, S)
    return root.where(positive, torch.zeros_like(sq))


def latent_metric_loss(pred_interp: torch.Tensor, gt_start: torch.Tensor, gt_end: torch.Tensor,
                       alpha: torch.Tensor | float, idx: torch.Tensor) -> torch.Tensor:
    """Latent metric regularisation (LIMP; paper eq. 3-4).

    The mesh decoded from (1 - alpha) Z^1 + alpha Z^T should have the distances
    D_ref = (1 - alpha) D(GT^1) + alpha D(GT^T). Measured on a vertex subset, since a
    full distance matrix at 6,890 vertices is 181 MB, with LIMP's relative error
    ((D_pred - D_ref) / (D_ref + 1e-3))^2 averaged over the ordered pairs i != j of the
    subset (the diagonal is 0 = 0 and is left out). We use Euclidean distances over all
    sampled pairs, where LIMP used geodesically local pairs.

    Args:
        pred_interp: FloatTensor of shape (B, N, 3), the decoded interpolated mesh (metres).
        gt_start: FloatTensor of shape (B, N, 3), ground truth at the window's first frame.
        gt_end: FloatTensor of shape (B, N, 3), ground truth at the window's last frame.
        alpha: FloatTensor of shape (B,) (or a float), the interpolation weights.
        idx: LongTensor of shape (S,) shared by the batch or (B, S), S >= 2 vertex indices.

    Returns:
        Scalar FloatTensor (dimensionless).
    """
    for name, x in (("pred_interp", pred_interp), ("gt_start", gt_start), ("gt_end", gt_end)):
        if x.dim() != 3 or x.shape[-1] != 3 or x.shape != pred_interp.shape:
            raise ValueError(f"{name} must have shape (B, N, 3) like pred_interp "
                             f"{tuple(pred_interp.shape)}, got {tuple(x.shape)}")
    B = pred_interp.shape[0]
    alpha = torch.as_tensor(alpha, dtype=pred_interp.dtype, device=pred_interp.device)
    alpha = alpha.expand(B) if alpha.dim() == 0 else alpha
    if alpha.shape != (B,):
        raise ValueError(f"alpha must have shape (B,) = ({B},), got {tuple(alpha.shape)}")
    if idx.dim() == 1:
        idx = idx[None].expand(B, -1)  # (B, S)
    if idx.dim() != 2 or idx.shape[0] != B or idx.shape[1] < 2:
        raise ValueError(f"idx must have shape (S,) or (B, S) with S >= 2, got {tuple(idx.shape)}")

    def subset(x: torch.Tensor) -> torch.Tensor:  # (B, N, 3) -> (B, S, 3)
        return x.gather(1, idx[..., None].expand(-1, -1, 3))

    a = alpha[:, None, None]  # (B, 1, 1)
    d_start = _pairwise_distances(subset(gt_start))  # (B, S, S)
    d_end = _pairwise_distances(subset(gt_end))  # (B, S, S)
    d_ref = (1 - a) * d_start + a * d_end  # (B, S, S), paper eq. 4
    d_pred = _pairwise_distances(subset(pred_interp))  # (B, S, S)
    S = idx.shape[1]
    off_diagonal = ~torch.eye(S, dtype=torch.bool, device=idx.device)  # (S, S)
    rel = ((d_pred - d_ref) / (d_ref + 1e-3)).square()  # (B, S, S)
    return rel[:, off_diagonal].mean()


def bbox_centre(x: torch.Tensor) -> torch.Tensor:
    """Bounding-box centres (..., 1, 3) of meshes (..., N, 3): the midpoint of the min and max corners."""
    return (x.amin(dim=-2, keepdim=True) + x.amax(dim=-2, keepdim=True)) / 2


def centre(x: torch.Tensor) -> torch.Tensor:
    """Centre meshes (..., N, 3) on their own bounding-box centres (NPT's protocol)."""
    return x - bbox_centre(x)  # (..., N, 3)


def pmd(pred: torch.Tensor, gt: torch.Tensor, reduction: str = "mean") -> torch.Tensor:
    """Point-wise mesh distance, NPT's evaluation protocol (an MSE in m^2).

    Each mesh (each frame) is first centred on its own bounding-box centre, then the
    squared difference is averaged over vertices and xyz (and frames, batch). Papers
    report it x 1e-4: multiply by 1e4 to compare with their tables.

    Args:
        pred: FloatTensor of shape (..., N, 3), metres, vertex order of gt.
        gt: FloatTensor of the same shape, metres.
        reduction: "mean" for one scalar, "none" for one value per mesh, shape (...).

    Returns:
        FloatTensor, m^2: a scalar, or of shape (...) for ``reduction="none"``.
    """
    _check_xyz("pred", pred)
    if pred.shape != gt.shape:
        raise ValueError(f"pred and gt must have one shape, got {tuple(pred.shape)} and "
                         f"{tuple(gt.shape)}")
    if reduction not in ("mean", "none"):
        raise ValueError(f"reduction must be 'mean' or 'none', got {reduction!r}")

    per_mesh = (centre(pred) - centre(gt)).square().mean(dim=(-2, -1))  # (...)
    return per_mesh.mean() if reduction == "mean" else per_mesh


def laplacian_coordinates(v: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Uniform Laplacian (differential) coordinates: delta_i = v_i - mean of v_i's mesh neighbours.

    Args:
        v: FloatTensor of shape (B, T, N, 3), any length unit.
        faces: LongTensor of shape (F, 3) shared by the batch, or (B, F, 3) per sample.

    Returns:
        FloatTensor of shape (B, T, N, 3), in the unit of v (a vertex with no neighbour keeps itself).
    """
    if v.dim() != 4 or v.shape[-1] != 3:
        raise ValueError(f"v must have shape (B, T, N, 3), got {tuple(v.shape)}")
    B, T, N, _ = v.shape
    if faces.dim() == 2:
        faces = faces[None].expand(B, -1, -1)  # (B, F, 3)
    if faces.dim() != 3 or faces.shape[0] != B or faces.shape[2] != 3:
        raise ValueError(f"faces must have shape (F, 3) or (B, F, 3), got {tuple(faces.shape)}")
    # Directed edges of every face, both ways, with each sample's vertices offset into one
    # flat index space: (B * F * 6,) sources and destinations.
    offset = (torch.arange(B, device=faces.device) * N)[:, None, None]  # (B, 1, 1)
    src, dst = (e.reshape(-1) for e in directed_edges(faces + offset))  # (B * F * 6,) each
    degree = torch.zeros(B * N, dtype=v.dtype, device=v.device).index_add_(
        0, src, torch.ones_like(src, dtype=v.dtype)).clamp_min(1)  # (B*N,)
    flat = v.transpose(0, 1).reshape(T, B * N, 3)  # (T, B*N, 3)
    neighbour_sum = torch.zeros_like(flat).index_add_(1, src, flat[:, dst])  # (T, B*N, 3)
    d = flat - neighbour_sum / degree[None, :, None]
    return d.reshape(T, B, N, 3).transpose(0, 1)


def laplacian_loss(pred: torch.Tensor, gt: torch.Tensor, faces: torch.Tensor,
                   vertex_mask: torch.Tensor | None = None) -> torch.Tensor:
    """Squared error of the uniform Laplacian (differential) coordinates against ground truth.

    delta_i = v_i - mean of v_i's mesh neighbours: the local shape of the surface around
    each vertex, blind to where the vertex is. PMD averages positions, so a surface that is
    right on average but wrinkled vertex to vertex scores well there; its Laplacian
    coordinates are far off (the shipped model's surface normals were 21 degrees off, worse
    than not moving at all). Compared with ground truth, not with the target, because a
    bending elbow really changes the local shape.

    Args:
        pred: FloatTensor of shape (B, T, N, 3), metres.
        gt: FloatTensor of the same shape, metres.
        faces: LongTensor of shape (F, 3) shared by the batch, or (B, F, 3) per sample.
        vertex_mask: None, or BoolTensor of shape (B, N): average over these vertices only
            (a training subset's vertices that kept their whole 1-ring, `vertex_subset`).

    Returns:
        Scalar FloatTensor, m^2 (mean over batch, frames, vertices and xyz).
    """
    if pred.dim() != 4 or pred.shape[-1] != 3 or pred.shape != gt.shape:
        raise ValueError(f"pred and gt must have one shape (B, T, N, 3), got {tuple(pred.shape)} "
                         f"and {tuple(gt.shape)}")
    B, T, N, _ = pred.shape
    # one pass over both: the mesh's edge index is built once
    delta = laplacian_coordinates(torch.cat([pred, gt], dim=1), faces)  # (B, 2T, N, 3)
    error = (delta[:, :T] - delta[:, T:]).square()  # (B, T, N, 3)
    if vertex_mask is None:
        return error.mean()
    if vertex_mask.shape != (B, N):
        raise ValueError(f"vertex_mask must have shape (B, N) = {(B, N)}, got {tuple(vertex_mask.shape)}")
    weight = vertex_mask[:, None, :, None].to(error.dtype)  # (B, 1, N, 1)
    return (error * weight).sum() / (weight.sum() * T * 3).clamp_min(1)
