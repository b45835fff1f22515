"""Work done once: per-frame encodings and the target's own work, reused across windows, change nothing."""
import torch

from helpers import TINY
from lart_mini import LART, LARTConfig, transfer
from lart_mini.network.losses import centre
from lart_mini.pipeline.inference import _window_starts, _window_weights


def _model(**kw):
    torch.manual_seed(0)
    model = LART(LARTConfig(**{**TINY, **kw}))
    with torch.no_grad():
        model.attention.gamma.fill_(0.5) if model.attention is not None else None
        for p in model.decoder.parameters():  # SPAdaIN starts as identity: make the modulations matter
            p.add_(0.05 * torch.randn_like(p))
    return model.eval()


def _windowed_the_old_way(model, driving, target, window, overlap):
    """Every window through `model(...)` from scratch, outputs blended (what transfer did before)."""
    driving, target = centre(driving)[None], centre(target)[None]
    T, N2 = driving.shape[1], target.shape[1]
    out, weight = torch.zeros(1, T, N2, 3), torch.zeros(T)
    for s in _window_starts(T, window, window - overlap):
        w = _window_weights(T, s, s + window, overlap)
        out[:, s:s + window] += w[None, :, None, None] * model(driving[:, s:s + window], target)
        weight[s:s + window] += w
    return (out / weight[None, :, None, None])[0]


def test_encode_and_decode_equal_their_cached_parts():
    model = _model()
    driving, target = torch.randn(2, 3, 70, 3), torch.randn(2, 50, 3)
    with torch.no_grad():
        z = model.encode(driving, target)
        prepared = model.prepare_target(target)
        torch.testing.assert_close(model.latents(model.encode_frames(driving), prepared), z, rtol=1e-5, atol=1e-6)
        torch.testing.assert_close(model.decode(z, target, prepared=prepared), model.decode(z, target),
                                   rtol=1e-5, atol=1e-6)


def test_transfer_with_work_done_once_equals_every_window_from_scratch():
    for kw in ({}, {"use_attention": False, "use_temporal": False, "temporal_embedding": False}):
        model = _model(**kw)
        driving, target = torch.randn(11, 90, 3) * 0.3, torch.randn(60, 3) * 0.3  # N1 > max_keys: key subsample
        with torch.no_grad():
            old = _windowed_the_old_way(model, driving, target, window=3, overlap=1)
            for per_pass in (1, 3):
                new = transfer(model, driving, target, window=3, overlap=1, windows_per_pass=per_pass,
                               scale=(0.01, 100.0))
                torch.testing.assert_close(new, old, rtol=1e-5, atol=1e-6)
