"""The human's target bodies scored with an inference option, beside the checkpoint's plain release figures.

Shared by `mirror_average.py` and `self_correct.py` (run as scripts, each finds this file
beside it): the 6,890-vertex target and every body variant, 32 seen samples each, the same
samples as the checkpoint's eval.json, which holds the plain model's figures.
"""
from __future__ import annotations

import json

from lart_mini.pipeline.checkpoint import shipped
from lart_mini.pipeline.evaluation import evaluate, evaluate_bodies

SAMPLES = 32


def body_pairs(model, name: str, **how) -> list[tuple[str, dict, dict]]:
    """(label, plain figures from eval.json, figures with `how`) for each target body.

    Args:
        model: the checkpoint `name`, loaded. how: `evaluate`'s mirror= / self_correct=.
    """
    stored = json.loads(shipped(name).with_suffix(".eval.json").read_text())
    pairs = [("seen, 6,890-vertex target", stored["seen_smpl"],
              evaluate(model, "seen", samples=SAMPLES, target_resolution="smpl", **how))]
    pairs += [(variant, stored["bodies"][variant], r)
              for variant, r in evaluate_bodies(model, samples=SAMPLES, **how).items()]
    return pairs
