"""A real training run, small enough for the suite: it must learn motions it never saw.

200 steps x 4 fresh samples of a small LART (C = 64) on the human training split, half of
them exploring motions (data_gen.explore), then scored on the unseen families (kick, bow,
jump: never in training). About 70 s on one core of a 2-core Xeon.

The bar, 0.9 of the no-motion error on every unseen family, leaves a margin: two seeds of
this exact run measured 0.67-0.81 (24 samples), while an untrained model or one that learnt
to copy the target scores 1 or worse. A pipeline that breaks learning (a loss on the wrong
vertices, a decoder that ignores the driving motion, data whose ground truth is not the
target posed) fails it.
"""
from lart_mini import LARTConfig
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.run_config import TrainConfig
from lart_mini.pipeline.training import train

SMALL = LARTConfig(channels=64, encoder_widths=(32, 64), temporal_layers=1, max_keys=128)
# lr 2e-3 held for 80% of the run and phase 2 (metric loss, frames 4 apart) for the last 20%:
# a short run needs the steps at a high rate more than a long phase 2.
RUN = TrainConfig(steps=200, batch_size=4, lr=2e-3, milestones=(0.8,), phase2_start=0.8,
                  explore_prob=0.5, decode_vertices=400, seed=0, device="cpu",
                  log_every=20, checkpoint_every=200)


def test_a_short_training_run_beats_no_motion_on_every_unseen_family(tmp_path):
    model = load_model(train(SMALL, RUN, tmp_path / "run", progress=False))[0].eval()
    scores = evaluate(model, "unseen", samples=24, batch_size=4)
    ratios = {name: f["pmd"] / f["no_motion_pmd"] for name, f in scores["families"].items()}
    assert sorted(ratios) == ["bow", "jump", "kick"]
    assert all(r < 0.9 for r in ratios.values()), ratios
