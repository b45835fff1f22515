"""Decoding in vertex chunks, with every instance norm's statistics still over the whole mesh.

The decoder's activations are (B, T, N2, width) tensors. Past a few thousand target
vertices each one is tens of megabytes: every layer then streams from main memory, and
the C library hands blocks that large straight to the kernel (mmap), so each new tensor
is paid again in page faults. Computed whole, a 28,000- and a 100,000-vertex target cost
x1.36 and x1.53 the 6,890-vertex one per vertex on the 2-core Xeon (x1.31 and x1.32 on the
2-core EPYC), the excess in the element-wise operators. Decoding `chunk` vertices at a time
keeps the working set in cache and the blocks small enough to be reused.

A norm needs its statistics over every vertex before any vertex can be normalised, so
the decoder runs in passes, one per norm, each over all chunks: a pass writes one tensor
of the narrower block widths and accumulates its statistics (Chan et al.'s pairwise merge
of per-chunk means and sums of squares, as stable as the two-pass formula); the next pass
reads it. Between norms every operation is per vertex, so chunks are independent there.
The result equals `SPAdaINDecoder.forward` up to float rounding (sums in another order).

Two products are also regrouped, since nothing nonlinear lies between their factors: each
block's two output Linears and the Linear after the block (the next projection, or the
head) are folded into products straight to the next width (`SPAdaINResBlock.fused_output`), and the decoder's first Linear
is applied to the attention's values instead of to each vertex's latent (`decode_folded`).
On the shipped model that takes the matrix products per target vertex and frame from
about 389,000 to 255,000 multiply-adds.

Glossary: B batch, T frames, N2 target vertices, S vertices of a chunk, W a layer's width.
"""
from __future__ import annotations

from typing import Callable

import torch

from .encoder import IN_EPS


def chunks(n: int, size: int) -> list[slice]:
    """Consecutive slices of at most `size` covering range(n)."""
    if size < 1:
        raise ValueError(f"chunk size must be >= 1, got {size}")
    return [slice(s, min(s + size, n)) for s in range(0, n, size)]


class RunningStats:
    """Weighted mean and variance over the vertex axis, fed chunk by chunk.

    Matches `encoder.vertex_instance_norm`: weights are surface shares summing to 1 over
    the whole mesh (or None: every vertex alike), the variance is the biased one.
    """

    def __init__(self) -> None:
        self.total = self.mean = self.m2 = None  # each (B, T, 1, W) once fed (total: (B, 1, 1, 1) or a float)

    def add(self, x: torch.Tensor, weights: torch.Tensor | None) -> None:
        """Fold in a chunk x (B, T, S, W) with its weights (B, 1, S, 1) or None."""
        if weights is None:
            total = float(x.shape[-2])
            mean = x.mean(dim=-2, keepdim=True)  # (B, T, 1, W)
            m2 = (x - mean).square_().sum(dim=-2, keepdim=True)
        else:
            # The weighted sums over vertices as matrix products (w^T x): one read of x each,
            # where a multiply then a sum would write and read an x-sized product too.
            w_row = weights.transpose(-1, -2)  # (B, 1, 1, S)
            total = weights.sum(dim=-2, keepdim=True)  # (B, 1, 1, 1)
            mean = torch.matmul(w_row, x) / total  # (B, T, 1, W)
            m2 = torch.matmul(w_row, (x - mean).square_())  # (B, T, 1, W)
        if self.mean is None:
            self.total, self.mean, self.m2 = total, mean, m2
            return
        merged = self.total + total
        delta = mean - self.mean
        self.mean = self.mean + delta * (total / merged)
        self.m2 = self.m2 + m2 + delta.square() * (self.total * total / merged)
        self.total = merged

    def result(self, eps: float = IN_EPS) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, 1 / sqrt(var + eps)), each (B, T, 1, W): what `SPAdaIN.forward` takes as stats."""
        return self.mean, torch.rsqrt(self.m2 / self.total + eps)


def stream(decoder, first: Callable[[slice], torch.Tensor], xyz: torch.Tensor,
           weights: torch.Tensor | None, modulations: list, chunk: int) -> torch.Tensor:
    """`decoder`'s output, decoding `chunk` target vertices at a time.

    Args:
        decoder: an `SPAdaINDecoder`.
        first: chunk slice -> the first layer's output on those vertices,
            `decoder.projections[0](decoder.inputs(Z, xyz))` of shape (B, T, S, W), worked
            out per chunk (so no (B, T, N2, C) latent exists either; `decode_folded`).
        xyz: FloatTensor of shape (B, N2, 3), target coordinates in metres.
        weights: None, or the surface shares (B, N2, 1) of the whole mesh.
        modulations: `decoder.modulations(xyz)`.
        chunk: vertices per chunk.

    Returns:
        FloatTensor of shape (B, T, N2, 3), as `decoder(z, xyz, weights, modulations)`.
    """
    xyz4 = xyz[:, None]  # (B, 1, N2, 3)
    w = None if weights is None else weights[:, None]  # (B, 1, N2, 1)
    parts = chunks(xyz.shape[1], chunk)

    def cut(mods, sl):  # a block's modulations restricted to the chunk's vertices (views)
        return tuple(tuple(m[:, :, sl] for m in pair) for pair in mods)

    def run(fn: Callable[[slice], torch.Tensor], stats: RunningStats | None = None) -> dict:
        """fn over every chunk, feeding `stats` on the way: {chunk's first vertex: (B, T, S, W)}.

        Kept chunk by chunk, as the next pass reads them: one (B, T, N2, W) tensor would
        cost a copy of every chunk into it.
        """
        out = {}
        for sl in parts:
            out[sl.start] = y = fn(sl)  # (B, T, S, W)
            if stats is not None:
                stats.add(y, None if w is None else w[:, :, sl])
        return out

    # `produce(sl)` gives the current block's input on a chunk; it grows per block until a
    # norm forces a pass, then restarts from the chunks that pass kept. What follows each
    # block (the next projection, or the head) is folded into its output Linears.
    produce = first
    for block, mods, after in zip(decoder.blocks, modulations, decoder.afters()):
        fused = block.fused_output(after)
        if not block.norm1.normalize:  # no statistics needed: stays per vertex, fused
            def produce(sl, f=produce, b=block, m=mods, fused=fused):
                x, m = f(sl), cut(m, sl)
                main = b.first_half(x, xyz4[:, :, sl], None, m[0])
                return b.fused_second_half(x, main, xyz4[:, :, sl], m[1:], fused)
        else:
            x_stats, main_stats = RunningStats(), RunningStats()
            x = run(produce, x_stats)  # the block's input, chunk by chunk
            sx = x_stats.result()
            main = run(lambda sl, b=block, m=mods: b.first_half(x[sl.start], xyz4[:, :, sl], None, cut(m, sl)[0], sx),
                       main_stats)
            sm = main_stats.result()
            produce = (lambda sl, b=block, m=mods, x=x, main=main, sx=sx, sm=sm, fused=fused:
                       b.fused_second_half(x[sl.start], main[sl.start], xyz4[:, :, sl], cut(m, sl)[1:], fused,
                                           stats=(sm, sx)))
    out = run(lambda sl: decoder.coordinates(produce(sl), xyz4[:, :, sl]))
    return torch.cat([out[sl.start] for sl in parts], dim=2)  # (B, T, N2, 3)


def decode_folded(decoder, attention, frames, target, codes: torch.Tensor, chunk: int,
                  blend: torch.Tensor | None = None) -> torch.Tensor:
    """The decoder's output on Z = pose code + gamma * attention, `chunk` target vertices at a time.

    Z is worked out chunk by chunk and `stream` runs a pass per instance norm, so no
    (B, T, N2, C) tensor exists. The decoder's first Linear is applied to Z's parts before
    they are summed, since it is linear:
    W [pose + gamma A V, xyz] + b = W_z pose + gamma A (V W_z^T) + W_xyz xyz + b,
    A the attention weights. The pose code's term is then computed once per frame and the
    values' once per key (K of them, not N2), and the per-vertex (C + 3)-wide matrix
    product on Z disappears. Equal to `LART.decode(LART.latents(...))` up to float rounding.

    Args:
        decoder: an `SPAdaINDecoder`. attention: a `CrossAttention`, or None (NPT-style:
            Z is the pose code alone).
        frames: `EncodedFrames` of T frames (keys (B, T, K, D), values (B, T, K, C)).
        target: `PreparedTarget` with queries (B, N2, D), xyz (B, N2, 3), weights, modulations.
        codes: FloatTensor of shape (B, T, C), the frames' pose codes.
        chunk: target vertices per chunk.
        blend: None, or FloatTensor of shape (A,) of weights alpha for two frames (T = 2):
            decode the latents (1 - alpha) Z^1 + alpha Z^2 instead (latent interpolation,
            paper sec. 3.3). The first Linear is linear, so its output on a blend is the
            blend of its outputs.

    Returns:
        FloatTensor of shape (B, T, N2, 3), or (B, A, N2, 3) with a blend, metres.
    """
    first = decoder.projections[0]
    C = codes.shape[-1]
    w_z, w_xyz = first.weight[:, :C], first.weight[:, C:]  # (W, C), (W, 3)
    pose = codes @ w_z.T  # (B, T, W): W_z times the pose code, once per frame
    B = target.xyz.shape[0]
    if attention is not None:
        keys, values = shared_query_operands(attention, frames.keys, frames.values @ w_z.T)

    def first_layer(sl: slice) -> torch.Tensor:  # the first Linear's output on the chunk, (B, T, S, W)
        base = pose[:, :, None] + torch.addmm(first.bias, target.xyz[:, sl].flatten(0, 1), w_xyz.T).view(
            B, 1, sl.stop - sl.start, -1)  # (B, T, S, W)
        if attention is None:
            return base
        return attend_shared_queries(target.queries[:, sl], keys, values, base)

    if blend is not None:
        if codes.shape[1] != 2:
            raise ValueError(f"a blend mixes two frames, got {codes.shape[1]}")
        a = blend.to(codes.dtype)[None, :, None, None]  # (1, A, 1, 1)
        only = first_layer

        def first_layer(sl: slice) -> torch.Tensor:  # (B, A, S, W): the blend of the two frames' outputs
            ends = only(sl)  # (B, 2, S, W)
            return torch.lerp(ends[:, :1], ends[:, 1:], a)

    return stream(decoder, first_layer, target.xyz, target.weights, target.modulations, chunk)


def shared_query_operands(attention, keys: torch.Tensor, values: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Keys and values laid out once per call for `attend_shared_queries`.

    Args:
        attention: the `CrossAttention` (its gamma). keys: (B, T, K, D). values: (B, T, K, W).

    Returns:
        (keys as (B, D, T K), scaled by 1 / sqrt(D); values (B, T, K, W) times gamma).
    """
    B, T, K, D = keys.shape
    keys = (keys * D ** -0.5).permute(0, 3, 1, 2).reshape(B, D, T * K)  # (B, D, T K)
    return keys, values * attention.gamma  # (B, T, K, W)


def attend_shared_queries(q: torch.Tensor, keys: torch.Tensor, values: torch.Tensor,
                          base: torch.Tensor) -> torch.Tensor:
    """base + gamma softmax(q k^T / sqrt(D)) v, for one set of queries shared by every frame.

    `CrossAttention.attend`'s result (up to float rounding), faster at inference: the
    target is static, so all T frames' logits come from one matrix product of the queries
    with every frame's keys side by side, and each frame's weighted values are accumulated
    into `base` in place, where `scaled_dot_product_attention` would copy the queries T
    times, check for masked rows and add to the pose code in another pass.

    Args:
        q: FloatTensor of shape (B, S, D), S target vertices' queries.
        keys, values: `shared_query_operands` of the frames' keys and values, (B, D, T K)
            and (B, T, K, W).
        base: FloatTensor of shape (B, T, S, W), written in place.

    Returns:
        base, now (B, T, S, W).
    """
    B, T, K, _ = values.shape
    # in base's type: under autocast the softmax may come out in float32 and the values in
    # bfloat16, and a product written into `out` is not cast for it (no-ops otherwise)
    weights = torch.bmm(q, keys).view(B, q.shape[1], T, K).softmax(dim=-1).to(base.dtype)  # (B, S, T, K)
    values = values.to(base.dtype)
    for t in range(T):
        # out= rather than baddbmm_: the same kernel, and the profiler counts its FLOPs
        # (`bench.speed.transfer_matmul_flops`), which it does not for the in-place form
        torch.baddbmm(base[:, t], weights[:, :, t], values[:, t], out=base[:, t])  # (B, S, W)
    return base


def encoder_statistics(encoder, xyz: torch.Tensor, weights: torch.Tensor | None, chunk: int,
                       with_max: bool = False) -> tuple[list, torch.Tensor | None]:
    """Every norm's statistics of `encoder` over the whole mesh, `chunk` vertices at a time.

    Nothing of width C is stored: layer l's pass recomputes the (narrower, cheaper) layers
    before it on each chunk. With the statistics, `encoder(x, stats=...)` gives the
    features of any vertices x alone (the queries of the target, a frame's attention keys).

    Args:
        encoder: a `VertexEncoder`.
        xyz: FloatTensor of shape (..., N, 3), metres. weights: (..., N, 1) or None.
        with_max: also return the max over vertices of the features (the pose code's
            max-pool): the norm and ReLU are non-decreasing, so it is the norm and ReLU of
            the last Linear's max, exactly.

    Returns:
        ([(mean, 1 / std) per layer, each (..., 1, W)], the max (..., C) or None).
    """
    parts = chunks(xyz.shape[-2], chunk)
    stats, peak = [], None
    for depth in range(len(encoder.layers)):
        acc = RunningStats()
        for sl in parts:
            y = encoder.linear_output(xyz[..., sl, :], stats, depth)  # (..., S, W)
            acc.add(y, None if weights is None else weights[..., sl, :])
            if with_max and depth == len(encoder.layers) - 1:
                top = y.amax(dim=-2)  # (..., C)
                peak = top if peak is None else torch.maximum(peak, top)
        stats.append(acc.result())
    if peak is not None:
        mean, rstd = stats[-1]
        peak = ((peak - mean[..., 0, :]) * rstd[..., 0, :]).relu_()  # (..., C)
    return stats, peak
