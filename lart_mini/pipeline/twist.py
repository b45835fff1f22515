"""Twist gain: every elongated piece of the answer turned further about its own long axis.

The trained model under-twists limbs. With the package's best setting (via rest, rigidly
refined, driving-corrected, mirror-averaged) the human's arm segments end up 17-21 degrees
from the truth, most of it a twist about the bone, where the face normals err most; and the
twist the answer makes falls short of the one the segment had to make (the target as given
-> the truth) by about a third: the error's twist regresses on the needed one with slope
-0.35 (correlation -0.75; 64 seen samples, benchmarks/twist_gain.md). A twist moves a thin
limb's surface little, so PMD hardly sees it; its normals do.

So, needing no skeleton: around each of the rigid refinement's patch anchors (`rigid.patches`'
farthest-point samples, the same on a coarse or a fine mesh), the target's surface within
`RADIUS` x sqrt(its area) along the mesh's edges is a piece with a long axis a (the area-weighted covariance's first
eigenvector) and an elongation e = 1 - l2 / l1 (its first two eigenvalues: 0.6-0.85 on a
1,200-vertex human's arms and knees, 0.2-0.35 on its torso). The best rotation R of the piece
from the target onto the answer (Kabsch) is split into a twist theta about a and a swing
(R = R_swing R_twist(a, theta)), and the piece is turned on by `GAIN` x e x theta about the
answer's axis R a, through its centroid. A vertex lies in several pieces: it moves by the
blend of their turns' displacements, weighted by a kernel that falls smoothly to 0 at the
radius, so the pieces join without a seam. Statistics and blend are weighted by the
surface's vertex areas (surface integrals), so a finer meshing of the same surface gets
nearly the same correction. It knows no skeleton: a turn of the whole body about a limb's
axis is turned further on that limb too; the figures below are the net of it all.

Chosen by a rule fixed before its run, on the human's seen split (samples of seed 1, not the
release evaluation's; benchmarks/twist_gain.md): of gains 0-1.5, each with the elongation
itself or a limbs-only ramp of it, gain 0.5 with the elongation had the lowest face-normal
error among those not worse in PMD: 7.46 -> 7.40 degrees at 1,200 target vertices (64
samples) and 10.05 -> 9.91 at 6,890 (16), PMD level (2.620 -> 2.611 and 2.973 -> 2.956 x 1e-4),
the arm segments' twist from the truth 13.6 -> 12.8 degrees. A small step: most of the arms'
twist error is not the steady shortfall, and the shortfall is seen through the answer's own
noisy twist. On the release evaluation's samples, paired with the best setting: seen normals
7.67 -> 7.59 degrees and 9.04 -> 8.85 at 6,890 vertices, PMD level (2.98 -> 2.98, 3.53 -> 3.51);
the unseen families a little worse (PMD 4.64 -> 4.66, normals 7.10 -> 7.29). So it is an option,
not part of the best setting. Tried on the human only: the hand's and the quadruped's limbs
are elongated too, but nothing here was measured on them.

Dimensions: T frames, N target vertices, F faces, M pieces (one per patch).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.csgraph as csgraph
import torch

from lart_mini.meshes.validate import InputError, check_faces
from lart_mini.network.attention import farthest_point_indices
from lart_mini.network.density import vertex_areas
from .rigid import ANCHORS, edge_lengths, nearest_rotations

#: The further turn, as a share of each piece's own twist times its elongation (benchmarks/twist_gain.md).
GAIN = 0.5
#: A piece's reach along the surface, times sqrt(the target's area): about 13 cm on a 1.8 m^2
#: body, longer than a limb is thick and shorter than a segment.
RADIUS = 0.1


def rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3): turns by `angle` (...) radians about the unit vectors `axis` (..., 3) (Rodrigues)."""
    x, y, z = np.moveaxis(axis, -1, 0)
    zero = np.zeros_like(x)
    k = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def twist_angles(r: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """(...) radians: the twist about unit `axis` (..., 3) of rotations r (..., 3, 3), R = R_swing R_twist.

    From r's quaternion (w, v): 2 atan2(v . axis, w), in (-pi, pi].
    """
    w = np.sqrt(np.maximum(0.0, 1 + np.trace(r, axis1=-2, axis2=-1))) / 2
    v = np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1)
    # v / (4 w) is the quaternion's vector part; its direction and w's sign are what atan2 needs
    return 2 * np.arctan2((v * axis).sum(-1) / np.maximum(4 * w, 1e-12), w)


class Pieces:
    """Overlapping pieces of a surface, their long axes, and their turns (all surface integrals).

    Around each of `anchors` farthest-point samples (the rigid refinement's patch anchors,
    `rigid.patches`, in the same order), the surface within `radius` x sqrt(its area) along the
    mesh's edges, each vertex weighted by its area share times a kernel falling smoothly to 0
    at that reach.

    Args:
        vertices: array of shape (N, 3), metres: the surface the pieces are cut from (`rest`).
        faces: int array of shape (F, 3), checked.
        radius, anchors: see `RADIUS` and `rigid.ANCHORS` (capped by N).

    Attributes:
        rest: (N, 3) float64, the vertices. axis: (M, 3) each piece's long axis (unit).
        elongation: (M,) 1 - l2 / l1 of its covariance's two largest eigenvalues, in [0, 1].
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, radius: float = RADIUS, anchors: int = ANCHORS) -> None:
        q = np.asarray(vertices, dtype=np.float64)
        n, m = len(q), min(anchors, len(q))
        share = vertex_areas(torch.from_numpy(q), torch.from_numpy(faces))[:, 0].numpy()  # (N,), sums to 1
        import trimesh  # here, as the package's other users do: importing it costs start-up time

        reach = radius * np.sqrt(trimesh.triangles.area(q[faces]).sum())  # metres, from the surface's area
        # the pieces' centres: the rigid refinement's patch anchors (`rigid.patches` grows its patches from them)
        centres = farthest_point_indices(torch.from_numpy(q)[None], m)[0].numpy()  # (M,)
        dist = csgraph.dijkstra(edge_lengths(q, faces), directed=False, indices=centres, limit=reach)  # (M, N), inf beyond
        rows, cols = np.nonzero(np.isfinite(dist))
        # a kernel falling smoothly to 0 at the reach, times the surface's shares: surface integrals
        kernel = sparse.csr_matrix((share[cols] * (1 - dist[rows, cols] / reach) ** 2, (rows, cols)), shape=(m, n))
        total = np.asarray(kernel.sum(1)).ravel()  # > 0: every piece holds its centre
        self._mean = (sparse.diags(1 / total) @ kernel).tocsr()  # (M, N), rows sum to 1: a piece's mean
        held = np.asarray(kernel.sum(0)).ravel()
        # (N, M), rows sum to 1 (0 for a vertex in no piece): a vertex's blend of the pieces' turns
        self._blend = (sparse.diags(np.where(held > 0, 1 / np.maximum(held, 1e-300), 0.0)) @ kernel.T).tocsr()
        self.rest = q
        mean = self._mean @ q  # (M, 3)
        cov = (self._mean @ (q[:, :, None] * q[:, None, :]).reshape(n, 9)).reshape(m, 3, 3) \
            - mean[:, :, None] * mean[:, None, :]
        values, vectors = np.linalg.eigh(cov)  # ascending
        self.axis = vectors[:, :, 2]  # (M, 3), unit
        self.elongation = 1 - values[:, 1] / np.maximum(values[:, 2], 1e-30)  # (M,), in [0, 1]

    def rotations(self, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """(M, 3, 3): each piece's best rotation (Kabsch, its kernel's weights) turning src (N, 3) onto dst (N, 3).

        src and dst are any two point sets in the pieces' vertex order (the rest, an answer, or
        another body's points at each vertex's counterpart).
        """
        n = len(self.rest)
        s_mean, d_mean = self._mean @ src, self._mean @ dst  # (M, 3)
        cross = (self._mean @ (src[:, :, None] * dst[:, None, :]).reshape(n, 9)).reshape(-1, 3, 3) \
            - s_mean[:, :, None] * d_mean[:, None, :]
        return nearest_rotations(cross)

    def turned(self, frame: np.ndarray, turns: np.ndarray) -> np.ndarray:
        """(N, 3): `frame` (N, 3) with each piece turned by turns (M, 3, 3) about its centroid, blended.

        A piece's turn E moves x by (E - I)(x - centroid); a vertex moves by the blend of its
        pieces' moves (small turns add nearly as rotations would), so they join without a seam.
        """
        n = len(frame)
        extra = turns - np.eye(3)
        linear = (self._blend @ extra.reshape(-1, 9)).reshape(n, 3, 3)  # (N, 3, 3)
        pivot = self._blend @ np.einsum("mab,mb->ma", extra, self._mean @ frame)  # (N, 3): the blend of (E - I) centroid
        return frame + np.einsum("nab,nb->na", linear, frame) - pivot


class TwistGain:
    """Everything of the correction that depends on the target alone, and the correction itself.

    Args:
        target: array or tensor of shape (N, 3), metres: the target as given.
        faces: int array or tensor of shape (F, 3), the target's triangles.
        gain: see `GAIN` (0: the answer unchanged). radius: see `RADIUS`. anchors: how many
            pieces (`rigid.ANCHORS`, capped by N).
    """

    def __init__(self, target, faces, gain: float = GAIN, radius: float = RADIUS, anchors: int = ANCHORS) -> None:
        q = np.asarray(torch.as_tensor(target).detach().cpu(), dtype=np.float64)
        f = check_faces(faces, len(q), "target faces")
        if not np.isfinite(gain) or gain < 0:
            raise InputError(f"the twist gain must be a finite number >= 0, got {gain}")
        if not radius > 0:
            raise InputError(f"the twist pieces' radius must be positive, got {radius}")
        self.gain = gain
        self.pieces = Pieces(q, f, radius, anchors)
        self.axis, self.elongation = self.pieces.axis, self.pieces.elongation

    def __call__(self, answer: torch.Tensor) -> torch.Tensor:
        """The corrected answer.

        Args:
            answer: FloatTensor of shape (T, N, 3) or (N, 3), metres, in the target's vertex order.

        Returns:
            FloatTensor of the same shape, dtype and device.
        """
        n = len(self.pieces.rest)
        if answer.dim() not in (2, 3) or answer.shape[-2:] != (n, 3):
            raise InputError(f"the answer to turn must have shape (T, {n}, 3) or ({n}, 3), got {tuple(answer.shape)}")
        if self.gain == 0:
            return answer
        p = answer.detach().cpu().double().numpy()
        frames = p[None] if p.ndim == 2 else p  # (T, N, 3)
        out = np.empty_like(frames)
        for t, frame in enumerate(frames):
            r = self.pieces.rotations(self.pieces.rest, frame)  # (M, 3, 3): turns the target's pieces onto the answer's
            theta = twist_angles(r, self.axis)  # (M,)
            extra = rotations(np.einsum("mab,mb->ma", r, self.axis), self.gain * self.elongation * theta)
            out[t] = self.pieces.turned(frame, extra)
        out = out[0] if p.ndim == 2 else out
        return torch.from_numpy(out).to(answer.device, answer.dtype)
