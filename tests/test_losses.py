"""Each loss against a naive python loop, plus the cases where it must be exactly zero."""

import math

import pytest
import torch

from lart_mini.network.losses import (edge_loss, edge_vector_loss, laplacian_loss, latent_metric_loss, pmd,
                                      reconstruction_loss)

B, T, N, F, S = 2, 3, 11, 13, 5
DTYPE = torch.float64


def rand(*shape, seed=0):
    return torch.randn(*shape, generator=torch.Generator().manual_seed(seed), dtype=DTYPE)


def random_faces(n_vertices, n_faces, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.stack([torch.randperm(n_vertices, generator=g)[:3] for _ in range(n_faces)])


def rigid(x, seed=0):
    """Rotate and translate points of shape (B, N, 3)."""
    q, _ = torch.linalg.qr(rand(3, 3, seed=seed))
    if torch.det(q) < 0:
        q = -q
    return x @ q.T + rand(3, seed=seed + 1)


def dist(a, b):
    return math.sqrt(sum((float(a[i]) - float(b[i])) ** 2 for i in range(3)))


def test_reconstruction_loss_matches_loop():
    pred, gt = rand(B, T, N, 3, seed=1), rand(B, T, N, 3, seed=2)
    total = sum((float(pred[b, t, n, i]) - float(gt[b, t, n, i])) ** 2
                for b in range(B) for t in range(T) for n in range(N) for i in range(3))
    assert reconstruction_loss(pred, gt).item() == pytest.approx(total / (B * T * N * 3))


def edge_loss_loop(pred, target, faces):
    """pred (B, T, N, 3), target (B, N, 3), faces (B, F, 3)."""
    total, count = 0.0, 0
    for b in range(pred.shape[0]):
        for t in range(pred.shape[1]):
            for face in faces[b].tolist():
                face_sum = 0.0
                for j in range(3):
                    u, v = face[j], face[(j + 1) % 3]
                    ratio = dist(pred[b, t, u], pred[b, t, v]) / dist(target[b, u], target[b, v])
                    face_sum += abs(ratio - 1)
                total += face_sum
                count += 1
    return total / count


def test_edge_loss_matches_loop_for_shared_and_per_sample_faces():
    target, pred = rand(B, N, 3, seed=3), rand(B, T, N, 3, seed=4)
    faces = random_faces(N, F)
    per_sample = torch.stack([random_faces(N, F, seed=5), random_faces(N, F, seed=6)])
    assert edge_loss(pred, target, faces).item() == pytest.approx(
        edge_loss_loop(pred, target, faces[None].expand(B, -1, -1)))
    assert edge_loss(pred, target, per_sample).item() == pytest.approx(
        edge_loss_loop(pred, target, per_sample))
    # (B, N, 3) predictions are one frame.
    assert edge_loss(pred[:, 0], target, faces).item() == pytest.approx(
        edge_loss_loop(pred[:, :1], target, faces[None].expand(B, -1, -1)))


def test_edge_loss_zero_for_rigid_motion_and_three_for_doubling():
    target, faces = rand(B, N, 3, seed=7), random_faces(N, F)
    assert edge_loss(rigid(target), target, faces).item() == pytest.approx(0, abs=1e-12)
    # Every edge twice as long: |2 - 1| per edge, 3 edges per face.
    assert edge_loss(2 * target, target, faces).item() == pytest.approx(3.0)


def test_edge_vector_loss_matches_loop_and_vanishes_for_a_translated_copy():
    pred, gt, ref = rand(B, T, N, 3, seed=11), rand(B, T, N, 3, seed=12), rand(B, N, 3, seed=13)
    faces = random_faces(N, F)
    total = 0.0
    for b in range(B):
        for t in range(T):
            for f in faces.tolist():
                for i, j in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
                    e = [float(pred[b, t, i, k] - pred[b, t, j, k] - gt[b, t, i, k] + gt[b, t, j, k]) for k in range(3)]
                    total += sum(x * x for x in e) / dist(ref[b, i], ref[b, j]) ** 2
    assert edge_vector_loss(pred, gt, ref, faces).item() == pytest.approx(total / (B * T * F * 3))
    per_sample = torch.stack([faces, random_faces(N, F, seed=1)])
    assert edge_vector_loss(gt + rand(3, seed=14), gt, ref, per_sample).item() == pytest.approx(0, abs=1e-12)


def test_edge_vector_loss_counts_a_twist_nearly_as_a_swing_where_pmd_hardly_does():
    # A thin cylinder (radius 0.04 of its length 1) turned by a about its own axis (a twist)
    # and about a cross axis (a swing).
    u, h = torch.meshgrid(torch.linspace(0, 2 * math.pi, 13, dtype=DTYPE)[:-1], torch.linspace(-0.5, 0.5, 9, dtype=DTYPE),
                          indexing="ij")
    tube = torch.stack([0.04 * torch.cos(u), 0.04 * torch.sin(u), h], -1).reshape(-1, 3)  # (108, 3), axis z
    ring = lambda k, r: (k % 12) * 9 + r  # noqa: E731
    faces = torch.tensor([f for k in range(12) for r in range(8) for f in
                          ((ring(k, r), ring(k + 1, r), ring(k, r + 1)), (ring(k + 1, r), ring(k + 1, r + 1), ring(k, r + 1)))])
    a = 0.1
    c, s = math.cos(a), math.sin(a)
    twist = torch.tensor([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=DTYPE)
    swing = torch.tensor([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=DTYPE)
    ref = tube[None]
    losses = [edge_vector_loss((tube @ r.T)[None, None], tube[None, None], ref, faces).item() for r in (twist, swing)]
    # |R e - e|^2 = 2 (1 - cos a) |e|^2 at most: for an edge across the turn's axis
    assert max(losses) <= 2 * (1 - c) + 1e-12
    # a twist leaves the edges along the bone as they are, so it counts less, but within 3x
    # of the swing; PMD counts it tens of times less on a limb this thin
    pmds = [pmd((tube @ r.T)[None], tube[None]).item() for r in (twist, swing)]
    assert losses[1] < 3 * losses[0] and pmds[1] > 20 * pmds[0]


def metric_loss_loop(pred, start, end, alpha, idx):
    """idx (B, S); mean over ordered pairs i != j."""
    total, count = 0.0, 0
    for b in range(pred.shape[0]):
        a = float(alpha[b])
        s = idx.shape[1]
        for p in range(s):
            for q in range(s):
                if p == q:
                    continue
                i, j = int(idx[b, p]), int(idx[b, q])
                d_ref = (1 - a) * dist(start[b, i], start[b, j]) + a * dist(end[b, i], end[b, j])
                d_pred = dist(pred[b, i], pred[b, j])
                total += ((d_pred - d_ref) / (d_ref + 1e-3)) ** 2
                count += 1
    return total / count


def test_latent_metric_loss_matches_loop_for_shared_and_per_sample_idx():
    pred, start, end = rand(B, N, 3, seed=8), rand(B, N, 3, seed=9), rand(B, N, 3, seed=10)
    alpha = torch.tensor([0.25, 0.8], dtype=DTYPE)
    shared = torch.tensor([0, 3, 4, 7, 10])
    per_sample = torch.tensor([[1, 2, 5, 6, 9], [10, 0, 8, 3, 4]])
    assert latent_metric_loss(pred, start, end, alpha, shared).item() == pytest.approx(
        metric_loss_loop(pred, start, end, alpha, shared[None].expand(B, -1)))
    assert latent_metric_loss(pred, start, end, alpha, per_sample).item() == pytest.approx(
        metric_loss_loop(pred, start, end, alpha, per_sample))


def test_latent_metric_loss_zero_when_distances_match():
    start, end = rand(B, N, 3, seed=11), rand(B, N, 3, seed=12)
    idx = torch.arange(N)
    zero = torch.zeros(B, dtype=DTYPE)
    assert latent_metric_loss(start, start, end, zero, idx).item() == 0
    one = torch.ones(B, dtype=DTYPE)
    assert latent_metric_loss(end, start, end, one, idx).item() == pytest.approx(0, abs=1e-20)
    # End frame = start frame moved rigidly: D is unchanged, so any alpha and any rigid
    # copy of the start give zero.
    moved = rigid(start, seed=13)
    alpha = torch.tensor([0.3, 0.6], dtype=DTYPE)
    loss = latent_metric_loss(rigid(start, seed=15), start, moved, alpha, idx)
    assert loss.item() == pytest.approx(0, abs=1e-20)
    assert latent_metric_loss(end, start, moved, 0.5, idx).item() > 1e-3  # and it can be non-zero


def test_latent_metric_loss_gradient_is_finite_with_repeated_vertices():
    pred = rand(B, N, 3, seed=14).requires_grad_()
    idx = torch.tensor([0, 0, 2, 5])  # vertex 0 twice: a zero distance inside the subset
    latent_metric_loss(pred, rand(B, N, 3, seed=1), rand(B, N, 3, seed=2), 0.5, idx).backward()
    assert torch.isfinite(pred.grad).all() and pred.grad.abs().sum() > 0


def test_pmd_by_hand_with_bounding_box_centring():
    # Three vertices; centring uses the bounding-box centre, not the mean.
    gt = torch.tensor([[0, 0, 0], [2, 0, 0], [0, 4, 0]], dtype=DTYPE)  # bbox centre (1, 2, 0)
    pred = torch.tensor([[1, 0, 0], [3, 1, 0], [1, 4, 0]], dtype=DTYPE)  # bbox centre (2, 2, 0)
    # Centred: gt (-1,-2,0) (1,-2,0) (-1,2,0); pred (-1,-2,0) (1,-1,0) (-1,2,0): one diff of 1 in y.
    assert pmd(pred, gt).item() == pytest.approx(1.0 / 9)


def test_pmd_is_zero_for_translated_copy_and_per_frame():
    gt = rand(B, T, N, 3, seed=16)
    shift = rand(B, T, 1, 3, seed=17)  # a different translation for every frame
    assert pmd(gt + shift, gt).item() == pytest.approx(0, abs=1e-24)
    pred = gt + 0.01 * rand(B, T, N, 3, seed=18)
    per_mesh = pmd(pred, gt, reduction="none")
    assert per_mesh.shape == (B, T)
    torch.testing.assert_close(per_mesh.mean(), pmd(pred, gt))


def test_pmd_matches_loop():
    pred, gt = rand(T, N, 3, seed=19), rand(T, N, 3, seed=20)
    total = 0.0
    for t in range(T):
        cp = [(max(pred[t, :, i].tolist()) + min(pred[t, :, i].tolist())) / 2 for i in range(3)]
        cg = [(max(gt[t, :, i].tolist()) + min(gt[t, :, i].tolist())) / 2 for i in range(3)]
        total += sum((float(pred[t, n, i]) - cp[i] - float(gt[t, n, i]) + cg[i]) ** 2
                     for n in range(N) for i in range(3))
    assert pmd(pred, gt).item() == pytest.approx(total / (T * N * 3))


def test_losses_reject_bad_shapes():
    x = rand(B, N, 3)
    with pytest.raises(ValueError, match="pred and gt"):
        pmd(x, x[:, :-1])
    with pytest.raises(ValueError, match="pred must have shape"):
        reconstruction_loss(x[..., :2], x[..., :2])
    with pytest.raises(ValueError, match="faces must have shape"):
        edge_loss(x, x, random_faces(N, F)[None].expand(B + 1, -1, -1))
    with pytest.raises(ValueError, match="alpha must have shape"):
        latent_metric_loss(x, x, x, torch.zeros(B + 1, dtype=DTYPE), torch.arange(4))
    with pytest.raises(ValueError, match="idx must have shape"):
        latent_metric_loss(x, x, x, 0.5, torch.arange(1))


def test_laplacian_loss_matches_loop_and_vanishes_for_a_translated_copy():
    pred, gt = rand(B, T, N, 3, seed=1), rand(B, T, N, 3, seed=2)
    faces = torch.stack([random_faces(N, F, seed=3), random_faces(N, F, seed=4)])  # (B, F, 3) per sample
    total = 0.0
    for b in range(B):
        neighbours = {i: [] for i in range(N)}
        for f in faces[b].tolist():  # each face gives each corner its two others (repeats kept)
            for k in range(3):
                neighbours[f[k]] += [f[(k + 1) % 3], f[(k + 2) % 3]]
        for t in range(T):
            for i in range(N):
                nb = neighbours[i]  # a vertex in no face: its Laplacian coordinate is the vertex itself
                d_pred = pred[b, t, i] - (pred[b, t, nb].mean(0) if neighbours[i] else 0)
                d_gt = gt[b, t, i] - (gt[b, t, nb].mean(0) if neighbours[i] else 0)
                total += float((d_pred - d_gt).square().sum())
    expected = total / (B * T * N * 3)
    assert laplacian_loss(pred, gt, faces).item() == pytest.approx(expected, rel=1e-10)
    # blind to where the surface is: a translated copy has the same Laplacian coordinates
    assert laplacian_loss(gt + rand(3, seed=5), gt, faces).item() == pytest.approx(0, abs=1e-24)
    # but not to its local shape: moving one vertex changes it
    bumped = gt.clone()
    bumped[0, 0, faces[0, 0, 0]] += 0.1
    assert laplacian_loss(bumped, gt, faces).item() > 1e-5
    with pytest.raises(ValueError, match="one shape"):
        laplacian_loss(pred[:, 0], gt[:, 0], faces)
