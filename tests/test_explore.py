"""Exploring motions (training only): they cover every DOF's range, stay smooth and in limits,
keep ground truth exact, and never reach the test splits."""
from dataclasses import replace

import numpy as np
import pytest

from data_gen import TripletConfig, domain, make_triplet
from data_gen.dataset import centre
from data_gen.explore import EXPLORE, coverage_table
from data_gen.motions import frame_times

TIMES = frame_times(240)  # 8 s at 30 fps


@pytest.mark.parametrize("name", ["human", "hand", "quadruped"])
def test_training_range_contains_every_unseen_range(name):
    rows = coverage_table(name, samples=150)
    assert len(rows) == len(domain(name).sample_motion(np.random.default_rng(0), (EXPLORE,)).dof_table)
    for row in rows:
        (u_lo, u_hi), (t_lo, t_hi) = row["unseen"], row["train"]
        assert t_lo <= u_lo + 1e-9 and t_hi >= u_hi - 1e-9, row
    # The seen families alone do not cover the unseen ones: the reason exploring motions exist.
    if name == "human":
        gaps = [r["dof"] for r in rows if r["seen"][0] > r["unseen"][0] + 1e-9 or r["seen"][1] < r["unseen"][1] - 1e-9]
        assert {"pelvis.flex", "neck.flex", "spine2.flex"} <= set(gaps), gaps


@pytest.mark.parametrize("name", ["human", "hand", "quadruped"])
def test_exploring_motions_reach_each_dof_limit_and_stay_smooth(name):
    dom = domain(name)
    rng = np.random.default_rng(3)
    motions = [dom.sample_motion(rng, (EXPLORE,)) for _ in range(150)]
    table = motions[0].dof_table
    lo = {k: np.inf for k in table}
    hi = {k: -np.inf for k in table}
    for m in motions:
        for k, v in m.dofs(TIMES).items():
            low, high = table[k][1]
            assert v.min() >= low - 1e-12 and v.max() <= high + 1e-12, k
            # smooth at 30 fps: the fastest harmonic (0.9 Hz) at full reach moves < 0.6 rad/frame
            assert np.abs(np.diff(v)).max() < 0.2 * (high - low) + 1e-9, k
            lo[k], hi[k] = min(lo[k], v.min()), max(hi[k], v.max())
        assert not m.root_translation(TIMES).any()
    for k, (_, (low, high)) in table.items():
        assert lo[k] == pytest.approx(low) and hi[k] == pytest.approx(high), k  # clipping reaches both ends


def test_exploring_motion_is_a_pure_function_of_its_seed():
    dom = domain("human")
    a = dom.sample_motion(np.random.default_rng(5), (EXPLORE,))
    b = dom.sample_motion(np.random.default_rng(5), (EXPLORE,))
    assert a == b
    da, db = a.dofs(TIMES), b.dofs(TIMES)
    assert da.keys() == db.keys() and all(np.array_equal(da[k], db[k]) for k in da)


@pytest.mark.parametrize("name", ["human", "hand", "quadruped"])
def test_explore_prob_mixes_training_samples_and_keeps_ground_truth_exact(name):
    dom = domain(name)
    config = TripletConfig(split="train", explore_prob=0.5, shuffle=False, domain=name)
    families = [make_triplet(config, i).info["family"] for i in range(40)]
    share = families.count(EXPLORE) / len(families)
    assert 0.25 < share < 0.75, share
    assert set(families) - {EXPLORE} <= set(dom.seen)
    # ground truth is the target's shape posed with the driving motion, exactly
    i = families.index(EXPLORE)
    trip = make_triplet(config, i)
    shape_b = type(dom.sample_shape(np.random.default_rng(0)))(**trip.info["target_shape"])
    motion = dom.sample_motion(np.random.default_rng(0), (EXPLORE,))
    motion = type(motion)(EXPLORE, trip.info["params"])
    times = frame_times(config.frames, trip.info["start"], config.frame_step)
    expected = centre(dom.pose(dom.template("small"), shape_b, motion, times))
    np.testing.assert_array_equal(trip.ground_truth, expected)


def test_explore_prob_zero_leaves_samples_unchanged_and_test_splits_refuse_it():
    a = make_triplet(TripletConfig(split="train"), 7)
    b = make_triplet(TripletConfig(split="train", explore_prob=0.0), 7)
    np.testing.assert_array_equal(a.ground_truth, b.ground_truth)
    assert make_triplet(TripletConfig(split="train", explore_prob=1.0), 7).info["family"] == EXPLORE
    for split in ("seen", "unseen"):
        with pytest.raises(ValueError, match="train split only"):
            TripletConfig(split=split, explore_prob=0.5)
    with pytest.raises(ValueError, match="within"):
        TripletConfig(explore_prob=1.5)


def test_the_committed_coverage_table_is_current():
    from pathlib import Path

    from data_gen.explore import coverage_markdown

    committed = (Path(__file__).parents[1] / "data_gen" / "COVERAGE.md").read_text()
    assert committed == coverage_markdown(), "regenerate data_gen/COVERAGE.md with data_gen.explore.coverage_markdown()"


def test_driving_rest_prob_stands_the_driving_body_at_rest_and_keeps_the_target():
    base = TripletConfig(split="seen", seed=3, shuffle=False)
    dom = domain("human")
    for i in range(4):
        plain, still = make_triplet(base, i), make_triplet(replace(base, driving_rest_prob=1.0), i)
        # the same target (pose, shape, vertex order): only the motion is replaced by standing still
        assert np.array_equal(plain.target, still.target)
        assert still.info["driving_at_rest"] and still.info["family"] == "rest" and "driving_at_rest" not in plain.info
        shape_a = dom.shape(**still.info["driving_shape"])
        shape_b = dom.shape(**still.info["target_shape"])
        rest_a = centre(dom.shaped_rest(dom.template("small"), shape_a)[0])
        rest_b = centre(dom.shaped_rest(dom.template("small"), shape_b)[0])
        assert np.allclose(still.driving, rest_a[None].repeat(3, 0), atol=1e-6)
        assert np.allclose(still.ground_truth, rest_b[None].repeat(3, 0), atol=1e-6)  # the ground truth is the target at rest
    assert np.array_equal(make_triplet(base, 2).driving, make_triplet(replace(base, driving_rest_prob=0.0), 2).driving)
    half = [make_triplet(replace(base, driving_rest_prob=0.5, length=40), i).info.get("driving_at_rest", False)
            for i in range(40)]
    assert 8 <= sum(half) <= 32
    with pytest.raises(ValueError, match="driving_rest_prob"):
        TripletConfig(driving_rest_prob=-0.1)


def test_a_scaled_exploring_motion_is_its_angles_times_the_scale_and_scale_is_checked():
    dom = domain("quadruped")
    motion = dom.sample_motion(np.random.default_rng(2), (EXPLORE,))
    half = type(motion)(EXPLORE, {**motion.params, "scale": 0.5})
    full, scaled = motion.dofs(TIMES), half.dofs(TIMES)
    assert full.keys() == scaled.keys() and full
    for k in full:
        np.testing.assert_allclose(scaled[k], 0.5 * full[k], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="scale"):
        type(motion)(EXPLORE, {**motion.params, "scale": 1.5}).dofs(TIMES)


def _exploring_pairs(variant: TripletConfig, samples: int):
    """(plain, variant) triplets of each exploring sample of `variant` against it with explore_mild and
    explore_sync at 0, after checking every other sample is unchanged, and the variant's ground truth
    is its target shape posed with its motion, exactly."""
    base = replace(variant, explore_mild=0.0, explore_sync=0.0)
    dom = domain(variant.domain)
    for i in range(samples):
        a, b = make_triplet(base, i), make_triplet(variant, i)
        # the same sample otherwise: family, shapes, window start, target at rest or not
        for key in ("family", "start", "target_shape", "driving_shape", "target_at_rest"):
            assert a.info[key] == b.info[key], key
        if a.info["family"] != EXPLORE:
            np.testing.assert_array_equal(a.ground_truth, b.ground_truth)
            continue
        shape_b = type(dom.sample_shape(np.random.default_rng(0)))(**b.info["target_shape"])
        motion = type(dom.sample_motion(np.random.default_rng(0), (EXPLORE,)))(EXPLORE, b.info["params"])
        times = frame_times(variant.frames, b.info["start"], variant.frame_step)
        np.testing.assert_array_equal(b.ground_truth, centre(dom.pose(dom.template("small"), shape_b, motion, times)))
        yield a, b


def test_explore_mild_scales_only_exploring_motions_and_keeps_ground_truth_exact():
    mild = TripletConfig(split="train", explore_prob=0.5, shuffle=False, domain="quadruped", explore_mild=1.0)
    scales = []
    for a, b in _exploring_pairs(mild, 24):
        scales.append(b.info["params"]["scale"])
        assert {k: v for k, v in b.info["params"].items() if k != "scale"} == a.info["params"]
    assert len(scales) >= 5 and 0 <= min(scales) and max(scales) <= 1 and max(scales) - min(scales) > 0.3
    with pytest.raises(ValueError, match="explore_mild"):
        TripletConfig(explore_mild=1.5)


def test_dof_chains_hold_every_dof_once_from_the_root_end():
    dom = domain("quadruped")
    motion = dom.sample_motion(np.random.default_rng(0), (EXPLORE,))
    chains = motion.chains
    assert sorted(d for c in chains for d in c) == sorted(motion.dof_table)
    assert ("neck1.turn", "neck2.turn", "head.turn") in chains
    assert ("tail1.wag", "tail2.wag", "tail3.wag") in chains
    assert ("pelvis.yaw",) in chains  # no parent of the pelvis yaws
    # the human's hips join the pelvis's flexion: a chain may branch
    human = domain("human").sample_motion(np.random.default_rng(0), (EXPLORE,)).chains
    flex = next(c for c in human if "pelvis.flex" in c)
    assert flex[0] == "pelvis.flex" and {"left_hip.flex", "left_knee.flex", "spine2.flex"} <= set(flex)


@pytest.mark.parametrize("name", ["human", "hand", "quadruped"])
def test_a_synchronised_motion_moves_each_chain_as_one_within_the_ranges(name):
    dom = domain(name)
    rng = np.random.default_rng(3)
    moved = 0
    for _ in range(12):
        plain = dom.sample_motion(rng, (EXPLORE,))
        sync = type(plain)(EXPLORE, {**plain.params, "sync": True})
        d, again = sync.dofs(TIMES), sync.dofs(TIMES)
        assert d.keys() == again.keys() and all(np.array_equal(d[k], again[k]) for k in d)
        for chain in plain.chains:
            if chain[0] not in d:
                assert not any(k in d for k in chain)  # a chain moves whole or not at all
                continue
            moved += len(chain) > 1
            # every DOF at the same fraction s of its own range's end on that side of rest
            # (a DOF whose range ends at rest on that side stays there)
            lo = np.array([plain.dof_table[k][1][0] for k in chain])[:, None]
            hi = np.array([plain.dof_table[k][1][1] for k in chain])[:, None]
            x = np.stack([d[k] for k in chain])  # (K, T)
            assert (x >= lo - 1e-12).all() and (x <= hi + 1e-12).all()
            frac = np.where(x >= 0, x / np.where(hi > 0, hi, 1), x / np.where(lo < 0, -lo, 1))
            s = frac[np.abs(frac).argmax(axis=0), np.arange(x.shape[1])]  # (T,) the chain's shared s
            expected = np.where(s >= 0, s * hi, -s * lo)
            np.testing.assert_allclose(x, expected, atol=1e-12)
    assert moved >= 6


def test_explore_sync_changes_only_exploring_motions_and_keeps_ground_truth_exact():
    sync = TripletConfig(split="train", explore_prob=0.5, shuffle=False, domain="quadruped", explore_sync=1.0)
    synced = 0
    for a, b in _exploring_pairs(sync, 16):
        synced += 1
        assert b.info["params"] == {**a.info["params"], "sync": True}
        assert not np.array_equal(a.ground_truth, b.ground_truth)
    assert synced >= 4
    with pytest.raises(ValueError, match="explore_sync"):
        TripletConfig(explore_sync=-0.1)
