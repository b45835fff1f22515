"""Chunked inference (`network.streaming`) equals the whole-mesh computation.

In float64, where re-ordered sums agree to ~1e-15 (float32 would differ by rounding that
depends on the CPU's kernels). Chunk sizes cover one vertex, sizes that do not divide N,
and one chunk larger than the mesh.
"""
import pytest
import torch

from helpers import TINY
from lart_mini import LART, LARTConfig, transfer
from lart_mini.meshes.validate import InputError
from lart_mini.network.density import surface_weights
from lart_mini.network.encoder import IN_EPS, vertex_instance_norm
from lart_mini.network.streaming import RunningStats, chunks

CHUNKS = (1, 7, 16, 1000)
VARIANTS = ({}, {"norm_weights": "vertex"}, {"output": "absolute"},
            {"use_attention": False, "use_temporal": False, "temporal_embedding": False})
TIGHT = dict(rtol=1e-10, atol=1e-10)


def _model(**kw):
    torch.manual_seed(0)
    model = LART(LARTConfig(**{**TINY, **kw}))
    with torch.no_grad():
        if model.attention is not None:
            model.attention.gamma.fill_(0.5)
        for p in model.decoder.parameters():  # SPAdaIN starts as identity: make the modulations matter
            p.add_(0.05 * torch.randn_like(p))
    return model.double().eval()


def test_chunks_cover_the_range_once_in_order():
    assert [(s.start, s.stop) for s in chunks(10, 4)] == [(0, 4), (4, 8), (8, 10)]
    assert chunks(3, 5) == [slice(0, 3)]
    with pytest.raises(ValueError, match="chunk size"):
        chunks(3, 0)


@pytest.mark.parametrize("weighted", [False, True])
def test_running_stats_merged_over_chunks_equal_the_whole_mesh_norm(weighted):
    torch.manual_seed(1)
    # a large mean against a small spread: where a naive sum of squares would lose digits
    x = (5.0 + 0.01 * torch.randn(2, 3, 37, 4)).double()  # (B, T, N, W)
    w = surface_weights(torch.randn(2, 1, 37, 3).double()) if weighted else None  # (B, 1, N, 1)
    expected = vertex_instance_norm(x, weights=w)
    for size in CHUNKS:
        acc = RunningStats()
        for sl in chunks(37, size):
            acc.add(x[:, :, sl], None if w is None else w[:, :, sl])
        mean, rstd = acc.result()
        torch.testing.assert_close((x - mean) * rstd, expected, **TIGHT)
        assert acc.result(eps=IN_EPS)[1].shape == (2, 3, 1, 4)


@pytest.mark.parametrize("kw", VARIANTS)
def test_chunked_encoding_and_decoding_equal_the_whole_mesh_path(kw):
    model = _model(**kw)
    torch.manual_seed(2)
    driving, target = torch.randn(2, 3, 90, 3).double(), torch.randn(2, 53, 3).double()  # N1 > max_keys
    with torch.no_grad():
        frames, prepared = model.encode_frames(driving), model.prepare_target(target)
        codes = model.window_codes(frames)
        expected = model.decode(model.latents(frames, prepared, codes=codes), target, prepared=prepared)
        for size in CHUNKS:
            f, p = model.encode_frames(driving, size), model.prepare_target(target, chunk=size)
            torch.testing.assert_close(f.pooled, frames.pooled, **TIGHT)
            for got, want in ((f.keys, frames.keys), (f.values, frames.values), (p.queries, prepared.queries)):
                assert (got is None) == (want is None)
                if got is not None:
                    torch.testing.assert_close(got, want, **TIGHT)
            torch.testing.assert_close(model.decode_in_chunks(f, p, codes, size), expected, **TIGHT)


def test_transfer_gives_the_same_frames_for_any_vertex_chunk():
    model = _model()
    driving, target = (torch.randn(7, 90, 3) * 0.3).double(), (torch.randn(53, 3) * 0.3).double()
    scale = (0.01, 100.0)
    with torch.no_grad():
        expected = transfer(model, driving, target, vertex_chunk=10**6, scale=scale)
        for size in (1, 16):
            torch.testing.assert_close(transfer(model, driving, target, vertex_chunk=size, scale=scale), expected, **TIGHT)
    with pytest.raises(InputError, match="vertex_chunk"):
        transfer(model, driving, target, vertex_chunk=0, scale=scale)


@pytest.mark.parametrize("chunk", [7, 1000])
def test_interpolate_decodes_the_blended_latents_chunk_by_chunk(chunk, monkeypatch):
    # (1 - a) Z^1 + a Z^2 decoded whole (the paper's interpolation, written out) against
    # `interpolate`, which blends the first layer's outputs and streams the decoder
    import lart_mini.pipeline.inference as inference
    from lart_mini.network.losses import centre

    monkeypatch.setattr(inference, "DECODE_CHUNK", chunk)
    model = _model()
    torch.manual_seed(3)
    start, end, target = (0.3 * torch.randn(90, 3)).double(), (0.3 * torch.randn(90, 3)).double(), (0.3 * torch.randn(53, 3)).double()
    scale = (0.01, 100.0)
    with torch.no_grad():
        got = inference.interpolate(model, start, end, target, steps=5, scale=scale)
        driving, t = centre(torch.stack([start, end])[None]), centre(target[None])
        z = model.encode(driving, t)  # (1, 2, 53, C)
        alpha = torch.linspace(0, 1, 5).double()[:, None, None]
        want = model.decode(((1 - alpha) * z[0, 0] + alpha * z[0, 1])[None], t)[0]
    assert got.shape == (5, 53, 3)
    torch.testing.assert_close(got, want, **TIGHT)

