"""Decoding a vertex subset in training: whole 1-rings, exact faces, and the model's plumbing."""
import numpy as np
import pytest
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini import LART, LARTConfig
from lart_mini.network.losses import edge_vector_loss, pmd, reconstruction_loss
from lart_mini.pipeline.training import training_loss
from lart_mini.network.vertex_subset import batch_subset, gather_vertices, ring_subset

from helpers import TINY


@pytest.fixture(scope="module")
def sample():
    return TripletDataset(TripletConfig(split="train", length=2, seed=3))[0]


def test_ring_subset_holds_distinct_vertices_and_exactly_the_faces_among_them(sample):
    faces = sample["target_faces"].numpy()
    N = sample["target"].shape[0]
    chosen, sub_faces = ring_subset(faces, N, 400, np.random.default_rng(0))
    assert chosen.shape == (400,) and len(set(chosen.tolist())) == 400
    inside = np.isin(faces, chosen).all(axis=1)  # brute force: faces with all three corners chosen
    assert len(sub_faces) == inside.sum()
    np.testing.assert_array_equal(np.sort(chosen[sub_faces], axis=None), np.sort(faces[inside], axis=None))
    # seeds bring whole fans: far more faces survive than a uniform pick of as many vertices keeps
    uniform = np.random.default_rng(0).choice(N, 400, replace=False)
    assert len(sub_faces) > 3 * np.isin(faces, uniform).all(axis=1).sum()
    again, _ = ring_subset(faces, N, 400, np.random.default_rng(0))
    np.testing.assert_array_equal(chosen, again)
    with pytest.raises(ValueError, match="size"):
        ring_subset(faces, N, N + 1, np.random.default_rng(0))


def test_batch_subset_pads_faces_with_each_samples_own_faces(sample):
    faces = torch.stack([sample["target_faces"], sample["target_faces"].flip(0)])
    index, sub, complete = batch_subset(faces, sample["target"].shape[0], 300, torch.Generator().manual_seed(1))
    assert index.shape == (2, 300) and complete.shape == (2, 300) and sub.shape[0] == 2 and sub.shape[2] == 3
    assert 30 < int(complete.sum()) < 2 * 300  # every seed, at least, kept its whole ring
    assert int(sub.min()) >= 0 and int(sub.max()) < 300
    for b in range(2):
        real = {tuple(f) for f in faces[b].tolist()}
        assert all(tuple(index[b, f].tolist()) in real for f in sub[b])


def test_laplacian_loss_on_complete_rings_is_the_whole_meshs_there(sample):
    from lart_mini.network.losses import laplacian_loss

    faces, N = sample["target_faces"], sample["target"].shape[0]
    gt = sample["ground_truth"][None]  # (1, T, N, 3)
    pred = gt + 0.01 * torch.randn_like(gt)
    index, sub, complete = batch_subset(faces[None], N, 400, torch.Generator().manual_seed(2))
    on_subset = laplacian_loss(gather_vertices(pred, index), gather_vertices(gt, index), sub, complete)
    # the whole mesh's loss restricted to the same vertices, from an independent mask over N
    mask = torch.zeros(1, N, dtype=torch.bool)
    mask[0, index[0][complete[0]]] = True
    torch.testing.assert_close(on_subset, laplacian_loss(pred, gt, faces[None], mask), rtol=1e-5, atol=0)


def test_decoding_every_vertex_through_an_index_is_decoding_them_all():
    torch.manual_seed(0)
    # float64: the gathered and the whole decode sum in other orders, so float32 would
    # differ by CPU-dependent rounding; the same maths agrees here to ~1e-15
    model = LART(LARTConfig(**TINY)).double().eval()
    driving, target = torch.randn(2, 3, 30, 3).double(), torch.randn(2, 40, 3).double()
    perm = torch.stack([torch.randperm(40), torch.randperm(40)])
    with torch.no_grad():
        full = model(driving, target)  # (2, 3, 40, 3)
        z = model.encode(driving, target, index=perm)
        sub = model.decode(z, target, index=perm)
    torch.testing.assert_close(sub, gather_vertices(full, perm), rtol=1e-10, atol=1e-10)
    with torch.no_grad():
        part = model.decode(model.encode(driving, target, index=perm[:, :25]), target, index=perm[:, :25])
    assert part.shape == (2, 3, 25, 3) and torch.isfinite(part).all()


def test_a_target_prepared_for_a_subset_equals_the_whole_preparation_cut_down():
    # the modulations are made on the subset's coordinates instead of gathered from the whole
    # mesh's: the same values, and the same gradients reach the SPAdaIN weights
    torch.manual_seed(0)
    model = LART(LARTConfig(**TINY)).double()
    with torch.no_grad():
        for p in model.decoder.parameters():  # SPAdaIN starts as identity: make the modulations matter
            p.add_(0.05 * torch.randn_like(p))
    target, index = torch.randn(2, 40, 3).double(), torch.stack([torch.randperm(40)[:25], torch.randperm(40)[:25]])
    direct, cut = model.prepare_target(target, index=index), model.prepare_target(target).subset(index)
    for got, want in ((direct.xyz, cut.xyz), (direct.weights, cut.weights), (direct.queries, cut.queries)):
        torch.testing.assert_close(got, want, rtol=1e-12, atol=1e-12)
    grads = []
    for prepared in (direct, cut):
        mods = [m for block in prepared.modulations for pair in block for m in pair]
        assert all(m.shape[:3] == (2, 1, 25) for m in mods)
        model.zero_grad()
        sum((m * torch.arange(m.numel()).double().view_as(m).sin()).sum() for m in mods).backward(retain_graph=True)
        grads.append([p.grad.clone() for p in model.decoder.parameters() if p.grad is not None])
    assert len(grads[0]) == len(grads[1]) > 0
    for a, b in zip(*grads):
        torch.testing.assert_close(a, b, rtol=1e-10, atol=1e-12)


def _tiny_model_and_batch():
    """A tiny LART (seeded) and a batch of two training samples."""
    torch.manual_seed(0)
    model = LART(LARTConfig(**TINY))
    items = TripletDataset(TripletConfig(split="train", length=2, seed=3))
    return model, {k: torch.stack([items[0][k], items[1][k]]) for k in items[0]}


def _gen() -> torch.Generator:
    return torch.Generator().manual_seed(5)


def test_training_loss_on_a_subset_and_the_centred_reconstruction():
    model, batch = _tiny_model_and_batch()
    gen = _gen
    every = training_loss(model, batch, True, gen(), decode_vertices=0)
    # S >= N2 is "every vertex"
    torch.testing.assert_close(training_loss(model, batch, True, gen(), decode_vertices=10**6)["total"],
                               every["total"], rtol=0, atol=0)
    part = training_loss(model, batch, True, gen(), decode_vertices=300)
    assert all(torch.isfinite(v) for v in part.values()) and part["total"] != every["total"]
    # "centred" is PMD: blind to a translation of the ground truth, unlike the raw MSE
    shifted = {**batch, "ground_truth": batch["ground_truth"] + torch.tensor([0.3, -0.2, 0.1])}
    moved = training_loss(model, shifted, False, gen())
    still = training_loss(model, batch, False, gen())
    torch.testing.assert_close(moved["rec"], still["rec"], rtol=1e-5, atol=0)
    with torch.no_grad():
        pred = model(batch["driving"], batch["target"])
    torch.testing.assert_close(still["rec"], pmd(pred, batch["ground_truth"]), rtol=1e-5, atol=0)
    model.config.reconstruction = "raw"
    raw = training_loss(model, shifted, False, gen())
    torch.testing.assert_close(raw["rec"], reconstruction_loss(pred, shifted["ground_truth"]), rtol=1e-5, atol=0)


def test_the_deformation_term_joins_the_loss_only_with_a_weight_on_whole_and_subset_decodes():
    model, batch = _tiny_model_and_batch()
    gen = _gen
    for subset in (0, 300):
        without = training_loss(model, batch, False, gen(), decode_vertices=subset)
        assert "deformation" not in without
        model.config.deformation_weight = 0.01
        weighted = training_loss(model, batch, False, gen(), decode_vertices=subset)
        model.config.deformation_weight = 0.0
        assert weighted["deformation"] > 0
        torch.testing.assert_close(weighted["total"], without["total"] + 0.01 * weighted["deformation"], rtol=1e-6, atol=0)
    with torch.no_grad():
        pred = model(batch["driving"], batch["target"])
    model.config.deformation_weight = 1.0
    whole = training_loss(model, batch, False, gen())
    torch.testing.assert_close(whole["deformation"], edge_vector_loss(pred, batch["ground_truth"], batch["target"],
                                                                      batch["target_faces"]), rtol=1e-5, atol=0)


def test_directed_edges_are_every_face_edge_both_ways_for_numpy_and_torch():
    from lart_mini.network.edges import directed_edges, unique_edges

    faces = np.array([[0, 1, 2], [2, 1, 3]])
    src, dst = directed_edges(faces)
    by_hand = {(a, b) for f in faces.tolist() for a, b in zip(f, f[1:] + f[:1])}
    pairs = list(zip(src.tolist(), dst.tolist()))
    assert len(pairs) == 12 and set(pairs) == by_hand | {(b, a) for a, b in by_hand}
    assert pairs.count((1, 2)) == 2 and pairs.count((0, 1)) == 1  # interior edge once per face
    t_src, t_dst = directed_edges(torch.as_tensor(faces)[None].expand(3, -1, -1))
    assert t_src.shape == (3, 12) and (t_src[2].numpy() == src).all() and (t_dst[0].numpy() == dst).all()
    edges, counts = unique_edges(faces, return_counts=True)
    assert edges.tolist() == [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]] and counts.tolist() == [1, 1, 2, 1, 1]
    with pytest.raises(ValueError, match="faces must have shape"):
        directed_edges(np.zeros((4, 2), dtype=int))
