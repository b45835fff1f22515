"""Cross-attention correspondence between target and driving vertices (paper eq. 1-2).

Every target vertex asks (query) which driving vertices look like it (keys); the softmax
over driving vertices is a soft correspondence, and the answer is the attention-weighted
driving features (values). The nearest released code is CGT's block:
``Z = gamma * attention + pose code``, gamma a learned scalar that starts at 0, so
training starts as NPT's max-pooling model and lets the correspondence in gradually.

Cost (ours; the paper gives no bound): the queries are processed in chunks, and a driving mesh with
more than ``max_keys`` vertices is attended through an order-invariant subsample of its
vertices, so cost and memory stay linear in N1 and N2.

Glossary:
    B  batch    T  frames    N1 driving vertices    N2 target vertices
    K  keys actually attended, min(N1, max_keys)    C channels    D key width
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .config import LARTConfig
from .losses import centre


@torch.no_grad()
def farthest_point_indices(xyz: torch.Tensor, k: int) -> torch.Tensor:
    """Deterministic farthest point sampling that does not depend on vertex order.

    Starts from the vertex farthest from the bounding-box centre, then repeatedly adds the
    vertex farthest from those chosen. Every step depends on coordinates only, so
    permuting the vertices permutes the returned indices the same way (the selected
    *points* are identical), barring exact distance ties (duplicate vertices).

    Args:
        xyz: FloatTensor of shape (M, N, 3), metres.
        k: number of vertices to keep, 1 <= k <= N.

    Returns:
        LongTensor of shape (M, k), indices into N.
    """
    M, N, _ = xyz.shape
    current = centre(xyz).square().sum(-1).argmax(dim=1, keepdim=True)  # (M, 1): farthest from the bbox centre
    chosen = torch.empty(M, k, dtype=torch.long, device=xyz.device)
    chosen[:, :1] = current
    # Coordinate-major copy: each step is then a few contiguous vector ops, about twice
    # as fast as working on (M, N, 3) (the loop runs k times, so per-step overhead counts).
    xyz_t = xyz.permute(2, 0, 1).contiguous()  # (3, M, N)
    nearest = torch.full((M, N), float("inf"), dtype=xyz.dtype, device=xyz.device)
    for i in range(1, k):
        last = xyz_t.gather(2, current[None].expand(3, M, 1))  # (3, M, 1)
        torch.minimum(nearest, (xyz_t - last).square_().sum(0), out=nearest)  # (M, N)
        current = nearest.argmax(dim=1, keepdim=True)  # (M, 1)
        chosen[:, i:i + 1] = current
    return chosen


def chunked_attention(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor,
                      chunk: int) -> torch.Tensor:
    """softmax(q k^T / sqrt(D)) v, computed ``chunk`` queries at a time.

    On the CPU ``scaled_dot_product_attention`` materialises the whole weight matrix;
    chunking the queries bounds it to (..., chunk, K). Queries are independent, so the
    result equals the unchunked one.

    Args:
        q: FloatTensor of shape (B, T, N2, D).
        k: FloatTensor of shape (B, T, K, D).
        v: FloatTensor of shape (B, T, K, C).
        chunk: queries per call.

    Returns:
        FloatTensor of shape (B, T, N2, C).
    """
    parts = [F.scaled_dot_product_attention(q_part, k, v)  # (B, T, chunk, C)
             for q_part in q.split(chunk, dim=2)]
    return torch.cat(parts, dim=2)  # (B, T, N2, C)


class CrossAttention(nn.Module):
    """Target-to-driving cross-attention plus the expanded pose code (paper eq. 1-2).

    Args:
        channels: C, width of the features and of the values.
        key_dim: D, width of queries and keys.
        chunk: queries processed at once (memory bound).
        max_keys: above this many driving vertices, attend to a farthest-point subsample.
    """

    # Defaults are LARTConfig's, so a layer built alone behaves as the one inside LART.
    def __init__(self, channels: int, key_dim: int = LARTConfig.key_dim, chunk: int = LARTConfig.attention_chunk,
                 max_keys: int = LARTConfig.max_keys) -> None:
        super().__init__()
        self.chunk = chunk
        self.max_keys = max_keys
        self.to_q = nn.Linear(channels, key_dim)
        # No key bias: q . b_k is the same for every key, and softmax ignores a constant.
        self.to_k = nn.Linear(channels, key_dim, bias=False)
        self.to_v = nn.Linear(channels, channels)
        # gamma = 0 at init: the model starts as the max-pool (NPT) model (CGT, paper 3.2).
        self.gamma = nn.Parameter(torch.zeros(()))

    def select_keys(self, driving_features: torch.Tensor, driving: torch.Tensor) -> torch.Tensor:
        """Keep all driving vertices, or ``max_keys`` of them chosen by farthest point sampling.

        Args:
            driving_features: FloatTensor of shape (B, T, N1, C), or of any per-vertex width
                (the coordinates themselves give the key vertices' positions).
            driving: FloatTensor of shape (B, T, N1, 3), the driving coordinates (metres).

        Returns:
            FloatTensor of shape (B, T, K, C), K = min(N1, max_keys).
        """
        idx = self.key_indices(driving)  # (B, T, K) or None
        if idx is None:
            return driving_features
        C = driving_features.shape[-1]
        return driving_features.gather(2, idx[..., None].expand(-1, -1, -1, C))  # (B, T, K, C)

    def key_indices(self, driving: torch.Tensor) -> torch.Tensor | None:
        """Which driving vertices become keys: None for all of them (N1 <= max_keys), else the
        farthest-point subsample, one per frame so a frame's result does not depend on its window.

        Args:
            driving: FloatTensor of shape (..., N1, 3), metres.

        Returns:
            None, or LongTensor of shape (..., max_keys), indices into N1.
        """
        *lead, N1, _ = driving.shape
        if N1 <= self.max_keys:
            return None
        idx = farthest_point_indices(driving.reshape(-1, N1, 3), self.max_keys)  # (M, K)
        return idx.view(*lead, self.max_keys)

    def forward(self, target_features: torch.Tensor, driving_features: torch.Tensor,
                driving: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        """Z = gamma * Attention(q(target), k(driving), v(driving)) + pose code.

        Args:
            target_features: FloatTensor of shape (B, N2, C).
            driving_features: FloatTensor of shape (B, T, N1, C).
            driving: FloatTensor of shape (B, T, N1, 3), driving coordinates in metres
                (used only to choose the key subsample).
            pose: FloatTensor of shape (B, T, N2, C), the expanded pose code.

        Returns:
            FloatTensor of shape (B, T, N2, C), the per-vertex, per-frame latent Z.
        """
        return self.attend(self.to_q(target_features), *self.keys_values(driving_features, driving), pose)

    def keys_values(self, driving_features: torch.Tensor, driving: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Each driving frame's keys (B, T, K, D) and values (B, T, K, C): a function of the frame alone.

        Args: as `forward`. A caller sliding windows over a sequence computes them once per frame.
        """
        keys = self.select_keys(driving_features, driving)  # (B, T, K, C)
        return self.to_k(keys), self.to_v(keys)

    def attend(self, q: torch.Tensor, k: torch.Tensor, v: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        """Z = pose + gamma * softmax(q k^T / sqrt(D)) v.

        Args:
            q: FloatTensor of shape (B, N2, D), the target's queries (`to_q` of its features).
            k: FloatTensor of shape (B, T, K, D). v: FloatTensor of shape (B, T, K, C).
            pose: FloatTensor of shape (B, T, N2, C).

        Returns:
            FloatTensor of shape (B, T, N2, C).
        """
        B, T, N2, C = pose.shape
        # The target is static: one set of queries serves every frame (a view, no copy).
        q = q[:, None].expand(B, T, N2, q.shape[-1])  # (B, T, N2, D)
        attended = chunked_attention(q, k, v, self.chunk)  # (B, T, N2, C)
        return torch.addcmul(pose, attended, self.gamma)  # (B, T, N2, C), pose + gamma * attended

    def weights(self, target_features: torch.Tensor, driving_features: torch.Tensor,
                max_entries: int = 2**24) -> torch.Tensor:
        """The soft correspondence softmax(q k^T / sqrt(D)) for SMALL meshes only.

        Materialises the full (B, N2, N1) matrix over all driving vertices (no key
        subsample), for notebooks and tests; refuses more than ``max_entries`` weights.

        Args:
            target_features: FloatTensor of shape (B, N2, C).
            driving_features: FloatTensor of shape (B, N1, C), one driving frame.

        Returns:
            FloatTensor of shape (B, N2, N1); each row sums to 1.
        """
        B, N2, _ = target_features.shape
        N1 = driving_features.shape[1]
        if B * N2 * N1 > max_entries:
            raise ValueError(f"attention weights would hold {B * N2 * N1} entries "
                             f"(> max_entries={max_entries}); this is for small meshes only")
        q = self.to_q(target_features)  # (B, N2, D)
        k = self.to_k(driving_features)  # (B, N1, D)
        logits = q @ k.transpose(1, 2) / q.shape[-1] ** 0.5  # (B, N2, N1)
        return logits.softmax(dim=-1)  # (B, N2, N1)
