"""Triplets, training and evaluation for every body domain (human, quadruped, hand)."""
from dataclasses import replace

import numpy as np
import pytest

from data_gen import DOMAINS, TripletConfig, domain, make_triplet
from lart_mini import LARTConfig
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.run_config import resolve_config
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.run_config import load_run_config
from lart_mini.pipeline.training import train

from helpers import TINY


@pytest.mark.parametrize("name", DOMAINS)
def test_every_domain_gives_exact_triplets_in_its_size_range(name):
    dom = domain(name)
    assert set(dom.seen).isdisjoint(dom.unseen) and set(dom.seen) | set(dom.unseen) == set(dom.families)
    lo, hi = dom.scale
    assert hi == pytest.approx(10 * lo)
    for split in ("train", "unseen"):
        s = make_triplet(TripletConfig(split=split, frames=3, domain=name, shuffle=False), 3)
        assert s.info["family"] in (dom.unseen if split == "unseen" else dom.seen)
        assert s.driving.shape == (3, 1200, 3) and s.ground_truth.shape == (3, 1200, 3)
        for mesh in (s.driving, s.target[None], s.ground_truth):
            assert np.isfinite(mesh).all()
            assert (lo <= np.ptp(mesh, axis=1).max(axis=1)).all() and (np.ptp(mesh, axis=1).max(axis=1) <= hi).all()
        # same joint angles: with the shapes swapped to equal, the ground truth is the driving mesh
        assert s.info["driving_shape"] != s.info["target_shape"]


def test_domains_draw_different_samples_and_refuse_unknown_names():
    # (that adding domains left the human's samples as they were is test_data_contract's golden record)
    a = make_triplet(TripletConfig(split="seen", domain="quadruped"), 0)
    b = make_triplet(TripletConfig(split="seen", domain="hand"), 0)
    assert a.driving.shape[1] == b.driving.shape[1] == 1200 and not np.allclose(a.driving, b.driving)
    with pytest.raises(ValueError, match="domain must be one of"):
        TripletConfig(domain="fish")
    with pytest.raises(ValueError, match="resolution must be one of"):
        TripletConfig(domain="hand", target_resolution="smpl")


@pytest.mark.parametrize("name", ["quadruped", "hand"])
def test_committed_domain_configs_train_and_evaluate(name, tmp_path):
    model_config, train_config = load_run_config(resolve_config(f"{name}_small"))
    assert train_config.domain == name
    # The shipped weights are not the tiny network's: no start, so nothing to mix back either.
    tc = replace(train_config, steps=2, batch_size=1, log_every=1, checkpoint_every=2, phase2_start=0.5,
                 init_from=None, init_mix=0.0)
    ckpt = train(LARTConfig(**{**model_config.to_dict(), **TINY}), tc, tmp_path / "run", progress=False)
    model, payload = load_model(ckpt)
    assert payload["train_config"]["domain"] == name
    r = evaluate(model, "unseen", samples=2, domain=name)
    assert np.isfinite(r["pmd"]) and r["no_motion_pmd"] > 0


@pytest.mark.parametrize("name", ["quadruped", "hand"])
def test_shipped_domain_checkpoints_load_on_the_cpu_and_beat_no_motion(name):
    import json

    from lart_mini.pipeline.inference import CHECKPOINTS, load_pretrained

    model = load_pretrained(f"{name}_small.pt")
    assert next(model.parameters()).device.type == "cpu"
    ev = json.loads((CHECKPOINTS / f"{name}_small.eval.json").read_text())
    assert ev["train_config"]["domain"] == name
    fresh = evaluate(model, "unseen", samples=4, domain=name)  # the file's numbers are reproducible in kind
    assert fresh["pmd"] < fresh["no_motion_pmd"]
    for r in ev["results"]:
        assert r["pmd"] < r["no_motion_pmd"], r
