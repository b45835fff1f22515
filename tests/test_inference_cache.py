"""Work done once: per-frame encodings and the target's own work, reused across windows, change nothing.

In float64: the cached and the uncached paths sum in other orders, so in float32 they
differ by rounding that depends on the CPU's kernels and thread count (3e-6 was seen); in
float64 the same maths agrees to ~1e-15, far inside the 1e-10 allowed.
"""
import torch

from helpers import TINY
from lart_mini import LART, LARTConfig, transfer
from lart_mini.network.losses import centre
from lart_mini.pipeline.windows import window_starts, window_weights


def _model(**kw):
    torch.manual_seed(0)
    model = LART(LARTConfig(**{**TINY, **kw}))
    with torch.no_grad():
        model.attention.gamma.fill_(0.5) if model.attention is not None else None
        for p in model.decoder.parameters():  # SPAdaIN starts as identity: make the modulations matter
            p.add_(0.05 * torch.randn_like(p))
    return model.double().eval()


def _windowed_the_old_way(model, driving, target, window, overlap):
    """Every window through `model(...)` from scratch, outputs blended (what transfer did before)."""
    driving, target = centre(driving)[None], centre(target)[None]
    T, N2 = driving.shape[1], target.shape[1]
    out, weight = torch.zeros(1, T, N2, 3, dtype=driving.dtype), torch.zeros(T, dtype=driving.dtype)
    for s in window_starts(T, window, window - overlap):
        w = window_weights(T, s, s + window, overlap)
        out[:, s:s + window] += w[None, :, None, None] * model(driving[:, s:s + window], target)
        weight[s:s + window] += w
    return (out / weight[None, :, None, None])[0]


def test_encode_and_decode_equal_their_cached_parts():
    model = _model()
    driving, target = torch.randn(2, 3, 70, 3).double(), torch.randn(2, 50, 3).double()
    with torch.no_grad():
        z = model.encode(driving, target)
        prepared = model.prepare_target(target)
        torch.testing.assert_close(model.latents(model.encode_frames(driving), prepared), z, rtol=1e-10, atol=1e-10)
        torch.testing.assert_close(model.decode(z, target, prepared=prepared), model.decode(z, target),
                                   rtol=1e-10, atol=1e-10)


def test_transfer_computes_each_frame_once_and_blends_codes_where_windows_overlap():
    for kw in ({}, {"use_attention": False, "use_temporal": False, "temporal_embedding": False}):
        model = _model(**kw)
        # float32 values (what transfer's input check keeps), held in float64 for the references
        driving, target = (torch.randn(11, 90, 3) * 0.3).double(), (torch.randn(60, 3) * 0.3).double()  # N1 > max_keys
        scale = (0.01, 100.0)
        with torch.no_grad():
            # a sequence that fits one window is exactly one forward pass
            short = transfer(model, driving[:3], target, scale=scale)
            torch.testing.assert_close(short, model(centre(driving[:3])[None], centre(target)[None])[0],
                                       rtol=1e-10, atol=1e-10)
            old = _windowed_the_old_way(model, driving, target, window=3, overlap=1)
            for per_pass in (1, 3, 11):
                new = transfer(model, driving, target, window=3, overlap=1, frames_per_pass=per_pass, scale=scale)
                # windows start at 0, 2, 4, 6, 8: frames 2, 4, 6 and 8 are shared by two windows
                alone = [0, 1, 3, 5, 7, 9, 10]
                torch.testing.assert_close(new[alone], old[alone], rtol=1e-10, atol=1e-10)
                # a shared frame is decoded once, from the mean of its two windows' codes
                d, t = centre(driving)[None], centre(target)[None]
                prepared = model.prepare_target(t)
                for f in (2, 4, 6, 8):
                    first = model.window_codes(model.encode_frames(d[:, f - 2:f + 1]))[:, -1:]
                    second = model.window_codes(model.encode_frames(d[:, f:f + 3]))[:, :1]
                    z = model.latents(model.encode_frames(d[:, f:f + 1]), prepared, codes=(first + second) / 2)
                    torch.testing.assert_close(new[f], model.decode(z, t)[0, 0], rtol=1e-10, atol=1e-10)
