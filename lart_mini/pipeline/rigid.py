"""As-rigid-as-possible refinement: the model's answer moved to the nearest surface made of the target's own patches, turned.

The model predicts every vertex on its own, and its errors are not smooth: the skin comes
out crumpled (face normals off by 16 degrees on the seen split, more than not moving at
all) and stretched (edge lengths off by 13%, where a posed body's stay within a few
percent), and limbs come out thinner than the target's. A posed body is, patch by patch,
the target's surface turned. So the answer P of every frame is replaced by the minimiser
X of the as-rigid-as-possible energy (Sorkine & Alexa, 2007) plus a pull towards P:

    E(X, R) = 1/2 sum_i sum_j~i w_ij |(x_i - x_j) - R_c(i) (q_i - q_j)|^2 + WEIGHT / A sum_i m_i |x_i - p_i|^2

over the target's mesh edges ij, with q the target's vertices, w_ij the cotangent weights
(the surface's Dirichlet energy, negative ones clamped to 0), m_i the vertex areas (a third
of every incident face's), A their sum (the target's area), and one rotation R_c per
patch c. The patches are the mesh's Voronoi cells (along its edges) of `ANCHORS`
farthest-point samples: the same patches whether the target has 1,200 or 100,000 vertices.
Both sums are surface integrals and WEIGHT is a pure number, so the balance is the same
however finely the target is meshed and whatever its size: sqrt(A / WEIGHT) is the length
below which the target's own shape wins over the answer.

The minimum is found by alternating the best rotations for X (Kabsch: one 3 x 3 SVD per
patch) and the best X for those rotations (one sparse linear solve). Both steps are linear
between the rotations and the next rotations' covariances, so for a long sequence that map is
one dense (3 M, 3 M) matrix made once per target (`RigidRefiner`), and `ITERATIONS` rounds cost
a matrix product and M SVDs a frame; a few frames (`ITERATIONS` x T <= M) solve each round
directly instead, which costs fewer solves than making the map. The positions are solved for
at the end.

It needs the target's faces. Chosen on the human's seen split (benchmarks/rigid.md).

Dimensions: T frames, N target vertices, F faces, M patches.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as sparse_linalg
import torch

from lart_mini.meshes.validate import InputError, check_faces
from lart_mini.network.attention import farthest_point_indices
from lart_mini.network.density import vertex_areas
from lart_mini.network.edges import unique_edges

#: Pull towards the model's answer, times the target's area (chosen on the seen split; benchmarks/rigid.md).
WEIGHT = 75.0
#: Rotation / position rounds, and patches each turned as one (chosen with WEIGHT).
ITERATIONS, ANCHORS = 20, 256
#: Right-hand sides per call of SuperLU's solve: it slows down per column beyond a few (at
#: 28,000 vertices, 256 columns took 4.6 s in one call and 0.45 s four at a time, 2-core EPYC).
_COLUMNS = 4


def nearest_rotations(covariance: np.ndarray) -> np.ndarray:
    """The rotations R (det +1) maximising trace(R S) for covariances S = sum_k a_k b_k^T.

    That R best turns the a_k onto the b_k (Kabsch): with S = U diag(s) V^T, R = V U^T,
    V's last column flipped where that would be a reflection.

    Args:
        covariance: array of shape (..., 3, 3).

    Returns:
        array of shape (..., 3, 3).
    """
    u, _, vh = np.linalg.svd(covariance)
    v = np.swapaxes(vh, -1, -2)
    # A reflection (det -1) fits a flat or degenerate patch as well: flip V's last axis.
    v[..., :, 2] *= np.sign(np.linalg.det(v @ np.swapaxes(u, -1, -2)))[..., None]
    return v @ np.swapaxes(u, -1, -2)


def cotangent_weights(vertices: np.ndarray, faces: np.ndarray) -> sparse.csr_matrix:
    """Symmetric (N, N) edge weights (cot a + cot b) / 2, a and b the angles opposite the edge.

    Negative weights (an edge opposite two obtuse angles) are clamped to 0, so the energy
    stays a sum of squares; a degenerate face adds nothing.

    Args:
        vertices: array of shape (N, 3), metres. faces: int array of shape (F, 3).
    """
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, o = faces[:, k], faces[:, (k + 1) % 3], faces[:, (k + 2) % 3]
        a, b = vertices[i] - vertices[o], vertices[j] - vertices[o]
        sine = np.linalg.norm(np.cross(a, b), axis=1)
        cot = np.where(sine > 0, (a * b).sum(1) / np.where(sine > 0, sine, 1.0), 0.0)
        rows += [i, j]
        cols += [j, i]
        vals += [cot / 2, cot / 2]
    n = len(vertices)
    w = sparse.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    w.data = np.maximum(w.data, 0.0)  # duplicate entries (both faces of an edge) were summed by tocsr
    w.eliminate_zeros()
    return w


def edge_lengths(vertices: np.ndarray, faces: np.ndarray) -> sparse.csr_matrix:
    """(N, N) the mesh's graph: each edge's length (metres, plus 1e-12 so that a zero-length edge
    still counts as one), one direction each, for `csgraph.dijkstra(..., directed=False)`."""
    i, j = unique_edges(faces).numpy().T
    n = len(vertices)
    return sparse.csr_matrix((np.linalg.norm(vertices[i] - vertices[j], axis=1) + 1e-12, (i, j)), shape=(n, n))


def patches(vertices: np.ndarray, faces: np.ndarray, anchors: int) -> np.ndarray:
    """(N,) each vertex's patch in [0, M): the nearest of M farthest-point anchors along the mesh's edges.

    Along the edges, so a hand resting on a hip is not one patch with it; a vertex no anchor
    reaches (in no face, or on a small piece of its own) takes the nearest anchor in space.
    """
    n = len(vertices)
    m = min(anchors, n)
    seeds = farthest_point_indices(torch.from_numpy(vertices)[None], m)[0].numpy()  # (M,)
    _, _, source = csgraph.dijkstra(edge_lengths(vertices, faces), directed=False, indices=seeds, min_only=True,
                                    return_predecessors=True)  # source: the nearest seed's vertex, -9999 if none
    where = np.full(n, -1)
    where[seeds] = np.arange(m)
    owner = np.where(source >= 0, where[np.maximum(source, 0)], -1)
    lost = owner < 0
    if lost.any():
        far = torch.cdist(torch.from_numpy(vertices[lost]), torch.from_numpy(vertices[seeds]))
        owner[lost] = far.argmin(dim=1).numpy()
    return owner


class RigidRefiner:
    """Everything of the refinement that depends on the target alone, and the refinement itself.

    Args:
        target: array or tensor of shape (N, 3), metres: the target as given.
        faces: int array or tensor of shape (F, 3), the target's triangles.
        weight, iterations, anchors: see `WEIGHT`, `ITERATIONS`, `ANCHORS` (iterations 0: the
            answer unchanged; anchors is capped by N).
    """

    def __init__(self, target, faces, weight: float = WEIGHT, iterations: int = ITERATIONS,
                 anchors: int = ANCHORS) -> None:
        q = np.asarray(torch.as_tensor(target).detach().cpu(), dtype=np.float64)
        f = check_faces(faces, len(q), "target faces")
        if not weight > 0:
            raise InputError(f"the rigid refinement's weight must be positive, got {weight}")
        if not isinstance(iterations, int) or iterations < 0:
            raise InputError(f"the rigid refinement's iterations must be a whole number >= 0, got {iterations!r}")
        if not isinstance(anchors, int) or anchors < 1:
            raise InputError(f"the rigid refinement's anchors must be a positive whole number, got {anchors!r}")
        self.iterations = iterations
        n = len(q)
        owner = patches(q, f, anchors)
        m = int(owner.max()) + 1
        weights = cotangent_weights(q, f)  # (N, N) CSR
        w = weights.tocoo()
        i, j = w.row, w.col
        edge = q[i] - q[j]  # (E, 3): every directed edge at rest
        # Per axis a, E_a[i, j] = w_ij (q_i - q_j)_a, and c_i = sum_j w_ij (q_i - q_j).
        edges = [sparse.csr_matrix((w.data * edge[:, a], (i, j)), shape=(n, n)) for a in range(3)]
        centre = np.stack([np.asarray(e.sum(axis=1)).ravel() for e in edges], axis=1)  # (N, 3)
        member = sparse.csr_matrix((np.ones(n), (np.arange(n), owner)), shape=(n, m))  # (N, M)
        # A patch's covariance S_c = sum_{i in c} sum_j w_ij e_ij (x_i - x_j)^T is, row a, G_a @ X
        # with G_a = member^T (diag(c_a) - E_a). Stacked over a: (3 M, N).
        self._covariance = sparse.vstack([member.T @ (sparse.diags(centre[:, a]) - edges[a]) for a in range(3)]).tocsr()
        # The solve's right-hand side 1/2 sum_j w_ij (R_c(i) + R_c(j)) e_ij is K @ (R's columns
        # stacked, (3 M, 3)), with K = [1/2 (diag(c_a) + E_a) member for a]: (N, 3 M).
        self._turned = sparse.hstack([0.5 * (sparse.diags(centre[:, a]) + edges[a]) @ member for a in range(3)]).tocsc()
        # m_i / A, the surface's shares: the same balance on a hand as on a body, in any unit.
        share = vertex_areas(torch.from_numpy(q), torch.from_numpy(f))[:, 0].numpy()  # (N,), sums to 1
        # A vertex in no face has no edges: a small pull keeps the matrix invertible and leaves it at the answer.
        self._pull = weight * np.maximum(share, 1e-9 / n)  # (N,)
        laplacian = sparse.diags(np.asarray(weights.sum(axis=1)).ravel()) - weights
        # Symmetric and positive definite: a symmetric ordering and no pivoting halve the factors' fill.
        self._factor = sparse_linalg.splu(sparse.csc_matrix(laplacian + sparse.diags(self._pull)),
                                          permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                          options={"SymmetricMode": True})
        self._map = None  # made when first needed (`_rounds_map`)
        self.patches = m

    def _rounds_map(self) -> np.ndarray:
        """The rounds' linear part: rotations' columns (3 M, 3) -> covariances' rows (3 M, 3): (3 M, 3 M).

        Made once, from 3 M solves: worth it when a call's rounds would solve for more columns
        than that (`__call__`), as for a long sequence; a few frames solve directly instead.
        """
        if self._map is None:
            self._map = np.concatenate([self._covariance @ self._solve(self._turned[:, s:s + 64].toarray())
                                        for s in range(0, 3 * self.patches, 64)], axis=1)  # 64 columns at a time
        return self._map

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        """(L + diag(pull))^-1 rhs for rhs (N, K), `_COLUMNS` columns a call."""
        return np.concatenate([self._factor.solve(np.ascontiguousarray(rhs[:, s:s + _COLUMNS]))
                               for s in range(0, rhs.shape[1], _COLUMNS)], axis=1)

    def __call__(self, answer: torch.Tensor) -> torch.Tensor:
        """The refined answer.

        Args:
            answer: FloatTensor of shape (T, N, 3) or (N, 3), metres, in the target's vertex order.

        Returns:
            FloatTensor of the same shape, dtype and device.
        """
        n = len(self._pull)
        if answer.dim() not in (2, 3) or answer.shape[-2:] != (n, 3):
            raise InputError(f"the answer to refine must have shape (T, {n}, 3) or ({n}, 3), got {tuple(answer.shape)}")
        if self.iterations == 0:
            return answer
        p = answer.detach().cpu().double().numpy()
        frames = p[None] if p.ndim == 2 else p  # (T, N, 3)
        T, m = len(frames), self.patches
        columns = frames.transpose(1, 0, 2).reshape(n, 3 * T)  # (N, T * 3): frames side by side
        pulled = self._solve(self._pull[:, None] * columns)  # (N, T * 3): L^-1 of the pull's share
        offset = self._covariance @ pulled  # (3 M, T * 3): the covariances' part that no rotation changes
        cov = self._covariance @ columns  # the first round's rotations are those of the answer itself
        # The rounds solve for 3 T columns each, the map is made from 3 M: the cheaper way (the same maths).
        rounds_map = self._rounds_map() if self._map is not None or self.iterations * T > m else None
        for round_ in range(self.iterations + 1):  # the last round's rotations give the positions
            # rows (a, c) and columns (t, b) -> S[t, c, a, b]
            r = nearest_rotations(cov.reshape(3, m, T, 3).transpose(2, 1, 0, 3))  # (T, M, 3, 3)
            stacked = r.transpose(3, 1, 0, 2).reshape(3 * m, 3 * T)  # R[t, c, b, a] at row (a, c), column (t, b)
            if round_ < self.iterations:
                cov = (rounds_map @ stacked if rounds_map is not None
                       else self._covariance @ self._solve(self._turned @ stacked)) + offset
        x = self._solve(self._turned @ stacked) + pulled  # (N, T * 3)
        out = x.reshape(n, T, 3).transpose(1, 0, 2)
        return torch.from_numpy(out[0] if p.ndim == 2 else out).to(answer.device, answer.dtype)

    def placed(self, answer: torch.Tensor, turns: np.ndarray) -> torch.Tensor:
        """The surface made of the target's patches turned by given rotations, pulled towards `answer`.

        The energy's minimiser X for fixed rotations (one solve, no rounds): where `__call__`
        takes each patch's rotation from the answer itself, here the caller gives it
        (`lart_mini.pipeline.driving_turns`: the driving body's own turns).

        Args:
            answer: FloatTensor of shape (T, N, 3), metres, in the target's vertex order.
            turns: array of shape (T, M, 3, 3), each patch's rotation from the target onto frame t.

        Returns:
            FloatTensor of shape (T, N, 3), the answer's dtype and device.
        """
        n, m = len(self._pull), self.patches
        if answer.dim() != 3 or answer.shape[-2:] != (n, 3):
            raise InputError(f"the answer to place must have shape (T, {n}, 3), got {tuple(answer.shape)}")
        if turns.shape != (len(answer), m, 3, 3):
            raise InputError(f"the patches' turns must have shape ({len(answer)}, {m}, 3, 3), got {turns.shape}")
        frames = answer.detach().cpu().double().numpy()
        T = len(frames)
        columns = frames.transpose(1, 0, 2).reshape(n, 3 * T)  # (N, T * 3): frames side by side
        stacked = turns.transpose(3, 1, 0, 2).reshape(3 * m, 3 * T)  # R[t, c, b, a] at row (a, c), column (t, b)
        x = self._solve(self._turned @ stacked + self._pull[:, None] * columns)  # (N, T * 3)
        return torch.from_numpy(x.reshape(n, T, 3).transpose(1, 0, 2).copy()).to(answer.device, answer.dtype)


def refine(answer: torch.Tensor, target, faces, weight: float = WEIGHT, iterations: int = ITERATIONS,
           anchors: int = ANCHORS) -> torch.Tensor:
    """`RigidRefiner(target, faces, weight, iterations, anchors)(answer)`: answer (T, N, 3) or (N, 3), metres."""
    return RigidRefiner(target, faces, weight, iterations, anchors)(answer)
