"""Triplets: determinism, shuffling, N1 != N2 ground truth, noise, splits, torch API, CLI."""
import numpy as np
import pytest
import torch
import trimesh

from data_gen import SEEN_FAMILIES, UNSEEN_FAMILIES, TripletConfig, TripletDataset, humanoid, make_triplet
from data_gen.dataset import centre, load_triplet, save_triplet
from lart_mini.cli import main as cli


def test_same_seed_same_sample_and_other_seed_differs():
    cfg = TripletConfig(split="train", noise=0.01)
    a, b = make_triplet(cfg, 5), make_triplet(cfg, 5)
    for name in ("driving", "target", "ground_truth", "driving_perm", "target_perm"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = make_triplet(TripletConfig(split="train", noise=0.01, seed=1), 5)
    assert not np.allclose(a.ground_truth, c.ground_truth)


def test_shapes_and_centring():
    t = make_triplet(TripletConfig(frames=4, target_resolution="smpl"), 0)
    assert t.driving.shape == (4, 1200, 3) and t.ground_truth.shape == (4, 6890, 3) and t.target.shape == (6890, 3)
    for mesh in (*t.driving, *t.ground_truth, t.target):
        np.testing.assert_allclose(mesh.max(0) + mesh.min(0), 0.0, atol=1e-12)


def test_unpermuting_a_shuffled_sample_recovers_the_unshuffled_one():
    shuffled = make_triplet(TripletConfig(shuffle=True), 3)
    plain = make_triplet(TripletConfig(shuffle=False), 3)
    inv_d, inv_t = np.argsort(shuffled.driving_perm), np.argsort(shuffled.target_perm)
    np.testing.assert_allclose(shuffled.driving[:, inv_d], plain.driving, atol=1e-12)
    np.testing.assert_allclose(shuffled.target[inv_t], plain.target, atol=1e-12)
    np.testing.assert_allclose(shuffled.ground_truth[:, inv_t], plain.ground_truth, atol=1e-12)
    # faces re-indexed with the vertices: the same triangles in space
    np.testing.assert_allclose(shuffled.target[shuffled.target_faces], plain.target[plain.target_faces], atol=1e-12)
    np.testing.assert_allclose(shuffled.driving[0][shuffled.driving_faces], plain.driving[0][plain.driving_faces],
                               atol=1e-12)
    assert not np.array_equal(shuffled.driving_perm, shuffled.target_perm[:1200])


def test_ground_truth_agrees_across_resolutions():
    # N1 != N2: the same shape and pose at two resolutions are the same body. Measured
    # over 10 seen samples: mean 1.75 mm, worst frame mean 3.1 mm, max 14.6 mm from the
    # small mesh's vertices to the SMPL-sized surface (mostly the coarse hands and feet,
    # which also move each mesh's bounding-box centre a little).
    small, big = humanoid("small"), humanoid("smpl")
    means = []
    for i in range(4):
        a = make_triplet(TripletConfig(split="seen", shuffle=False), i)
        b = make_triplet(TripletConfig(split="seen", shuffle=False, target_resolution="smpl"), i)
        assert a.info["family"] == b.info["family"]
        for f in range(3):
            surface = trimesh.Trimesh(b.ground_truth[f], big.faces, process=False)
            _, dist, _ = trimesh.proximity.closest_point(surface, a.ground_truth[f])
            assert dist.mean() < 0.004 and dist.max() < 0.02
            means.append(dist.mean())
    assert np.mean(means) < 0.0025
    assert small.num_vertices != big.num_vertices


def test_noise_is_gaussian_with_the_asked_sd_on_driving_only():
    clean = make_triplet(TripletConfig(noise=0.0), 2)
    noisy = make_triplet(TripletConfig(noise=0.01), 2)
    diff = noisy.driving - clean.driving
    assert abs(diff.std() - 0.01) < 0.0005 and abs(diff.mean()) < 0.0005
    np.testing.assert_array_equal(noisy.ground_truth, clean.ground_truth)


def test_splits_use_their_families_and_held_out_shapes():
    train = [make_triplet(TripletConfig(split="train"), i).info for i in range(30)]
    unseen = [make_triplet(TripletConfig(split="unseen"), i).info for i in range(15)]
    seen = [make_triplet(TripletConfig(split="seen"), i).info for i in range(15)]
    assert {i["family"] for i in train} <= set(SEEN_FAMILIES)
    assert {i["family"] for i in seen} <= set(SEEN_FAMILIES)
    assert {i["family"] for i in unseen} <= set(UNSEEN_FAMILIES) and len({i["family"] for i in unseen}) > 1
    train_heights = {i["target_shape"]["height"] for i in train} | {i["driving_shape"]["height"] for i in train}
    assert len(train_heights) < 60  # drawn from a finite pool of identities
    held_out = {i["target_shape"]["height"] for i in seen + unseen}
    assert not held_out & train_heights
    # held-out parameter seeds: seen-split motions are not the training ones
    assert {i["start"] for i in seen}.isdisjoint({i["start"] for i in train})


def test_no_nan_anywhere():
    for split in ("train", "seen", "unseen"):
        for i in range(10):
            t = make_triplet(TripletConfig(split=split, frame_step=4, frames=5), i)
            assert np.isfinite(t.driving).all() and np.isfinite(t.ground_truth).all() and np.isfinite(t.target).all()


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="split"):
        TripletConfig(split="test")
    with pytest.raises(ValueError, match="noise"):
        TripletConfig(noise=-1)
    with pytest.raises(IndexError):
        make_triplet(TripletConfig(split="seen"), 10_000)


def test_torch_dataset_and_disk_cache(tmp_path):
    ds = TripletDataset(split="seen", length=4, cache_dir=tmp_path)
    assert len(ds) == 4
    item = ds[1]
    assert item["driving"].dtype == torch.float32 and item["driving"].shape == (3, 1200, 3)
    assert item["target_faces"].dtype == torch.int64 and item["target_faces"].shape[1] == 3
    assert len(list(tmp_path.glob("*.npz"))) == 1
    again = ds[1]  # read back from the cache
    torch.testing.assert_close(again["ground_truth"], item["ground_truth"])
    loader = torch.utils.data.DataLoader(ds, batch_size=2)
    batch = next(iter(loader))
    assert batch["ground_truth"].shape == (2, 3, 1200, 3)


def test_save_and_load_round_trip(tmp_path):
    t = make_triplet(TripletConfig(split="unseen"), 0)
    save_triplet(tmp_path / "x.npz", t)
    back = load_triplet(tmp_path / "x.npz")
    np.testing.assert_array_equal(back.ground_truth, t.ground_truth)
    assert "family" in back.info["repr"]


def test_centre_uses_the_bounding_box():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 2, 4]])
    np.testing.assert_allclose(centre(v).min(0) + centre(v).max(0), 0)


def test_generate_command_writes_and_never_overwrites(tmp_path, capsys):
    out = tmp_path / "seen"
    assert cli(["generate", "--split", "seen", "--count", "3", "--out", str(out)]) == 0
    assert len(list(out.glob("*.npz"))) == 3 and (out / "config.json").exists()
    assert cli(["generate", "--split", "seen", "--count", "3", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert cli(["generate", "--split", "seen", "--count", "2", "--out", str(out), "--force"]) == 0


def test_demo_renders_a_png_and_keeps_existing_files(tmp_path):
    target = tmp_path / "demo.png"
    target.write_bytes(b"mine")
    assert cli(["demo", "--out", str(target)]) == 0
    assert target.read_bytes() == b"mine"
    from PIL import Image

    img = np.asarray(Image.open(tmp_path / "demo-1.png").convert("L"))
    assert (img < 200).mean() > 0.02  # bodies were drawn, not a blank page
