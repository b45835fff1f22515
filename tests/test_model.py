"""Properties of the LART model: shapes, vertex-order symmetries, gamma, gradients, overfit.

Odd, distinct sizes (B=2, T=3, N1=7, N2=11, C=12) so a swapped axis cannot pass unnoticed.
"""

import json

import pytest
import torch
import torch.nn.functional as F

from lart_mini.network.attention import CrossAttention, chunked_attention, farthest_point_indices
from lart_mini.network.config import LARTConfig
from lart_mini.network.encoder import vertex_instance_norm
from lart_mini.network.model import LART
from lart_mini.network.spadain import SPAdaIN

B, T, N1, N2, C = 2, 3, 7, 11, 12


def small_config(**overrides):
    base = dict(channels=C, encoder_widths=(8, 10), key_dim=6, max_frames=8,
                temporal_heads=4, attention_chunk=4)
    base.update(overrides)
    return LARTConfig(**base)


def make_model(dtype=torch.float64, gamma=0.7, seed=0, **overrides):
    torch.manual_seed(seed)
    model = LART(small_config(**overrides)).to(dtype).eval()
    if model.attention is not None:
        with torch.no_grad():
            model.attention.gamma.fill_(gamma)
    return model


def make_inputs(dtype=torch.float64, seed=1, b=B, t=T, n1=N1, n2=N2):
    g = torch.Generator().manual_seed(seed)
    driving = torch.randn(b, t, n1, 3, generator=g, dtype=dtype) * 0.5
    target = torch.randn(b, n2, 3, generator=g, dtype=dtype) * 0.5
    return driving, target


def test_output_and_latent_shapes():
    model = make_model()
    driving, target = make_inputs()
    assert model(driving, target).shape == (B, T, N2, 3)
    assert model.encode(driving, target).shape == (B, T, N2, C)


def test_single_frame_and_single_sample():
    model = make_model()
    driving, target = make_inputs(b=1, t=1, n1=5, n2=9)
    assert model(driving, target).shape == (1, 1, 9, 3)


def test_permuting_target_permutes_output():
    model = make_model()
    driving, target = make_inputs()
    perm = torch.randperm(N2, generator=torch.Generator().manual_seed(3))
    with torch.no_grad():
        out = model(driving, target)
        out_perm = model(driving, target[:, perm])
    assert (out_perm - out[:, :, perm]).abs().max() < 1e-10


def test_permuting_driving_vertices_leaves_output_unchanged():
    model = make_model()
    driving, target = make_inputs()
    g = torch.Generator().manual_seed(4)
    # A different permutation for every frame: nothing may rely on a shared vertex order.
    shuffled = torch.stack([driving[:, t, torch.randperm(N1, generator=g)] for t in range(T)], 1)
    with torch.no_grad():
        diff = (model(driving, target) - model(shuffled, target)).abs().max()
    assert diff < 1e-10


def test_gamma_zero_means_attention_contributes_nothing():
    with_attention = make_model(gamma=0.0)
    without = LART(small_config(use_attention=False)).double().eval()
    result = without.load_state_dict(with_attention.state_dict(), strict=False)
    assert result.missing_keys == []
    assert all(key.startswith("attention.") for key in result.unexpected_keys)
    driving, target = make_inputs()
    with torch.no_grad():
        torch.testing.assert_close(with_attention(driving, target), without(driving, target))
        with_attention.attention.gamma.fill_(0.5)
        diff = (with_attention(driving, target) - without(driving, target)).abs().max()
    assert diff > 1e-4


def test_every_parameter_gets_a_gradient():
    # float64 so that a dead parameter (gradient 0 up to rounding, ~1e-17) is caught.
    model = make_model(gamma=0.5).train()
    driving, target = make_inputs()
    out = model(driving, target)
    (out * torch.randn_like(out)).sum().backward()
    for name, p in model.named_parameters():
        assert p.grad is not None, name
        assert p.grad.abs().max() > 1e-10, f"{name} has zero gradient"


@pytest.mark.parametrize("overrides", [{}, {"norm_weights": "vertex"}, {"output": "absolute"}])
def test_folded_decoding_is_the_same_function_with_the_same_gradients(overrides):
    # training decodes with each block's output Linears and the Linear after it folded into one
    # product (SPAdaINResBlock.folded): the values and every parameter's gradient must match the
    # layers applied one by one (float64, the decoder's weights moved off their zero inits)
    model = make_model(gamma=0.5, **overrides).train()
    with torch.no_grad():
        for p in model.decoder.parameters():
            p.add_(0.05 * torch.randn_like(p))
    driving, target = make_inputs()
    z = model.encode(driving, target)
    probe = torch.randn(B, T, N2, 3, dtype=torch.float64)
    results = []
    for fold in (False, True):
        model.zero_grad()
        out = model.decode(z, target, fold=fold)
        (out * probe).sum().backward(retain_graph=True)
        results.append((out.detach(), {n: p.grad.clone() for n, p in model.named_parameters() if p.grad is not None}))
    (plain, plain_grads), (folded, folded_grads) = results
    torch.testing.assert_close(folded, plain, rtol=1e-10, atol=1e-12)
    assert folded_grads.keys() == plain_grads.keys() and len(plain_grads) > 20
    for name in plain_grads:
        torch.testing.assert_close(folded_grads[name], plain_grads[name], rtol=1e-9, atol=1e-12, msg=name)


def test_overfits_one_batch():
    torch.manual_seed(0)
    # Wider decoder than the derived (19, 9, 4): a 4-wide last block is a bottleneck.
    model = LART(small_config(channels=16, key_dim=8, decoder_widths=(32, 32)))
    driving, target = make_inputs(dtype=torch.float32)
    gt = target[:, None] + 0.2 * torch.randn(B, T, N2, 3)
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    # The rate falls to 1% by the end: at a constant 3e-3 Adam's loss spikes now and then near
    # the minimum, and whether a spike lands on the last step depended on the CPU's rounding.
    schedule = torch.optim.lr_scheduler.LinearLR(optimiser, start_factor=1.0, end_factor=0.01, total_iters=300)
    losses = []
    for _ in range(300):
        optimiser.zero_grad()
        loss = F.mse_loss(model(driving, target), gt)
        loss.backward()
        optimiser.step()
        schedule.step()
        losses.append(loss.item())
    # seeds 0-3 at 1 and 2 threads ended at 1e-11 to 2e-6 of the first loss
    assert losses[-1] < 1e-4 * losses[0], (losses[0], losses[-1])


def test_chunked_attention_equals_unchunked_and_explicit_softmax():
    torch.manual_seed(0)
    attention = CrossAttention(C, key_dim=6, chunk=3).double()
    target_features = torch.randn(B, N2, C, dtype=torch.float64)
    driving_features = torch.randn(B, T, N1, C, dtype=torch.float64)
    q = attention.to_q(target_features)[:, None].expand(B, T, N2, 6)
    k, v = attention.to_k(driving_features), attention.to_v(driving_features)
    chunked = chunked_attention(q, k, v, chunk=3)
    whole = chunked_attention(q, k, v, chunk=N2)
    torch.testing.assert_close(chunked, whole)
    for t in range(T):  # the (B, N2, N1) weights the notebook shows give the same result
        weights = attention.weights(target_features, driving_features[:, t])
        torch.testing.assert_close(weights.sum(-1), torch.ones(B, N2, dtype=torch.float64))
        torch.testing.assert_close(weights @ v[:, t], chunked[:, t])


def test_attention_chunk_does_not_change_the_model():
    driving, target = make_inputs()
    a, b = make_model(attention_chunk=2), make_model(attention_chunk=1000)
    with torch.no_grad():
        torch.testing.assert_close(a(driving, target), b(driving, target))


def test_weights_refuse_large_inputs():
    attention = CrossAttention(C, key_dim=6)
    with pytest.raises(ValueError, match="small meshes"):
        attention.weights(torch.zeros(1, 100, C), torch.zeros(1, 100, C), max_entries=9999)


def test_correspondence_map():
    model = make_model()
    driving, target = make_inputs()
    weights = model.correspondence(driving[:, 0], target)
    assert weights.shape == (B, N2, N1)
    torch.testing.assert_close(weights.sum(-1), torch.ones(B, N2, dtype=torch.float64))


def test_key_correspondence_is_the_attention_forward_computes():
    for max_keys in (5, 64):  # a subsample of the 7 driving vertices, then all of them
        model = make_model(max_keys=max_keys)
        driving, target = make_inputs(t=1)
        weights, keys = model.key_correspondence(driving[:, 0], target)
        K = min(N1, max_keys)
        assert weights.shape == (B, N2, K) and keys.shape == (B, K)
        torch.testing.assert_close(weights.sum(-1), torch.ones(B, N2, dtype=torch.float64))
        # weights @ values of those keys, scaled by gamma, is what the attention adds to the pose code
        frames = model.encode_frames(driving)
        prepared = model.prepare_target(target)
        codes = model.window_codes(frames)
        z = model.latents(frames, prepared, codes=codes)
        features = model.encoder(driving[:, 0], model.surface_weights(driving[:, 0]))
        values = model.attention.to_v(features.gather(1, keys[..., None].expand(-1, -1, C)))  # (B, K, C)
        added = model.attention.gamma * weights @ values  # (B, N2, C)
        torch.testing.assert_close(z[:, 0], codes[:, 0, None] + added)
        expected = farthest_point_indices(driving[:, 0], K) if K < N1 else torch.arange(N1).expand(B, N1)
        assert torch.equal(keys, expected)


def test_farthest_point_sampling_is_order_invariant():
    g = torch.Generator().manual_seed(5)
    xyz = torch.randn(2, 30, 3, generator=g)
    perm = torch.randperm(30, generator=g)
    idx = farthest_point_indices(xyz, 9)
    idx_perm = farthest_point_indices(xyz[:, perm], 9)
    for m in range(2):
        torch.testing.assert_close(xyz[m, idx[m]], xyz[m, perm][idx_perm[m]])
        assert len(set(idx[m].tolist())) == 9  # no vertex chosen twice
        centre = (xyz[m].amin(0) + xyz[m].amax(0)) / 2
        assert idx[m, 0] == (xyz[m] - centre).norm(dim=1).argmax()


def test_max_keys_subsample_keeps_driving_order_invariance():
    model = make_model(max_keys=4)  # N1 = 7 > 4: keys come from the subsample
    driving, target = make_inputs()
    perm = torch.randperm(N1, generator=torch.Generator().manual_seed(6))
    with torch.no_grad():
        out = model(driving, target)
        assert (out - model(driving[:, :, perm], target)).abs().max() < 1e-10
        full = make_model(max_keys=N1)(driving, target)  # same weights, all keys
    assert (out - full).abs().max() > 1e-6  # the subsample path was really taken


def test_npt_baseline_builds_runs_and_treats_frames_independently():
    config = LARTConfig.npt_baseline(channels=C, encoder_widths=(8, 10), max_frames=8)
    assert not config.use_attention and not config.use_temporal and config.metric_weight == 0
    model = LART(config).double().eval()
    assert model.attention is None
    driving, target = make_inputs()
    with torch.no_grad():
        out = model(driving, target)
        assert out.shape == (B, T, N2, 3)
        alone = model(driving[:, 1:2], target)  # frame 1 on its own
    torch.testing.assert_close(out[:, 1:2], alone)


def test_temporal_transformer_lets_frames_inform_each_other():
    driving, target = make_inputs()
    changed = driving.clone()
    changed[:, 2] += 0.3 * torch.randn(B, N1, 3, dtype=torch.float64)
    for use_temporal in (True, False):
        model = make_model(use_temporal=use_temporal)
        with torch.no_grad():
            diff = (model(driving, target)[:, 0] - model(changed, target)[:, 0]).abs().max()
        assert (diff > 1e-6) == use_temporal


def test_frame_offset_selects_temporal_embedding():
    model = make_model()
    driving, target = make_inputs()
    with torch.no_grad():
        assert (model(driving, target) - model(driving, target, frame_offset=2)).abs().max() > 1e-6
    with pytest.raises(ValueError, match="max_frames"):
        model(driving, target, frame_offset=6)  # frames 6..8, table has 8 rows


def test_encode_decode_and_latent_interpolation():
    model = make_model()
    driving, target = make_inputs()
    with torch.no_grad():
        z = model.encode(driving, target)
        torch.testing.assert_close(model.decode(z, target), model(driving, target))
        alpha = 0.0
        blend = (1 - alpha) * z[:, :1] + alpha * z[:, -1:]  # (B, 1, N2, C)
        torch.testing.assert_close(model.decode(blend, target), model(driving, target)[:, :1])


def test_absolute_output_is_bounded_like_npt():
    model = make_model(output="absolute")
    driving, target = make_inputs()
    with torch.no_grad():
        out = model(driving, 10 * target)
    assert out.abs().max() < 2


def test_different_vertex_counts_and_float32():
    model = make_model(dtype=torch.float32)
    driving, target = make_inputs(dtype=torch.float32, n1=13, n2=5)
    assert model(driving, target).shape == (B, T, 5, 3)


@pytest.mark.parametrize("driving_shape, target_shape, match", [
    ((2, 7, 3), (2, 11, 3), r"driving must have shape \(B, T, N1, 3\), got \(2, 7, 3\)"),
    ((2, 3, 7, 2), (2, 11, 3), "driving must have shape"),
    ((2, 3, 7, 3), (11, 3), r"target must have shape \(B, N2, 3\), got \(11, 3\)"),
    ((2, 3, 7, 3), (3, 11, 3), "same batch size"),
    ((2, 9, 7, 3), (2, 11, 3), "max_frames"),
])
def test_bad_shapes_raise(driving_shape, target_shape, match):
    model = make_model()
    with pytest.raises(ValueError, match=match):
        model(torch.zeros(driving_shape, dtype=torch.float64),
              torch.zeros(target_shape, dtype=torch.float64))


def test_decode_checks_latent_shape():
    model = make_model()
    with pytest.raises(ValueError, match="z must have shape"):
        model.decode(torch.zeros(B, T, N2, C + 1, dtype=torch.float64),
                     torch.zeros(B, N2, 3, dtype=torch.float64))


def test_config_presets_and_round_trip():
    paper = LARTConfig.paper()
    assert paper.channels == 1024 and paper.decoder_channels == (1027, 513, 256)
    config = small_config(decoder_widths=(9, 5))
    restored = LARTConfig.from_dict(json.loads(json.dumps(config.to_dict())))
    assert restored == config
    with pytest.raises(ValueError, match="unknown"):
        LARTConfig.from_dict({"chanels": 3})
    with pytest.raises(ValueError, match="output"):
        LARTConfig(output="tanh")


def test_instance_norm_matches_torch_and_spadain_starts_as_identity():
    x = torch.randn(B, T, N2, C, dtype=torch.float64)
    reference = F.instance_norm(x.reshape(B * T, N2, C).transpose(1, 2)).transpose(1, 2)
    torch.testing.assert_close(vertex_instance_norm(x), reference.reshape(B, T, N2, C))
    spadain = SPAdaIN(C).double()
    torch.testing.assert_close(spadain(x, torch.randn(B, 1, N2, 3, dtype=torch.float64)),
                               vertex_instance_norm(x))


def test_check_inputs_is_the_contract_forward_enforces():
    from helpers import TINY
    from lart_mini.meshes.validate import InputError

    model = LART(LARTConfig(**TINY))
    driving, target = torch.randn(2, 3, 40, 3), torch.randn(2, 50, 3)
    model.check_inputs(driving, target)  # a well-formed pair passes silently
    bad = {"driving must have shape": (driving[0], target), "same batch size": (driving, target[:1]),
           "NaN or inf": (driving, target.clone().index_fill_(1, torch.tensor([3]), float("nan"))),
           "floating point": (driving, target.long())}
    for message, (d, t) in bad.items():
        with pytest.raises(InputError, match=message):
            model.check_inputs(d, t)
        with pytest.raises(InputError, match=message):  # forward says the same
            model(d, t)
