"""A model of its own for bringing the target to rest: how far it gets, and a choice (it lost).

`via_rest` asks the model to bring a posed target to rest (the template at rest as the driving
sequence) and it undoes only part of the pose in one go: the package asks four times
(`via_rest.ROUNDS`), self-corrected at alpha 1. That task, a driving body standing still, is one
the model hardly saw in training. `configs/unpose_small.json` fine-tunes lart_small on it alone
(`driving_rest_prob` 1: the ground truth is the target at rest; 4,000 steps x 4 at 1e-4, 16
min on the 2-core EPYC). This script

1. measures, on the human's seen split, on samples that are not the release's (seed 1), how
   far each way of bringing a target to rest gets: the PMD of its estimate against the
   target's true rest pose (posed targets only), for lart_small as the package uses it and
   for the unposer at self-correction alphas u 0, 0.4 and 1, rounds 1-4;
2. chooses, by a rule written here before it ran: every answer self-corrected
   (`via_rest.ANSWER_ALPHA`), via rest and rigidly refined (the package's best combination),
   of the unposer's (rounds, u) and the share for a clearly posed target (0.8, 1), the setting
   whose mean over 1,200 (128 samples) and 6,890 (24) target vertices of PMD relative to the
   package's setting (lart_small unposing itself: 4 rounds, u = 1, share 0.8) is lowest.
   Writes `unposer.md`.

The result (unposer.md): in one round the unposer gets nearer rest than lart_small (5.31
against 6.79 x 1e-4 at 1,200 vertices), but it gains less from more rounds (3.22 at best, four
rounds at u = 0.4), and its full self-correction, miscalibrated by the fine-tune, makes it worse
(u = 1, one round: 16.03); lart_small in four self-corrected rounds reaches 2.35. Every unposer setting loses on the answers (the best
1.057 of the package's), so the package keeps lart_small bringing the target to rest, and no
unposer is shipped. Retrain one with `lart-mini train --config unpose_small --out
runs/unpose_small --threads 2`.

Run: python benchmarks/unposer.py runs/unpose_small/last.pt   (15 min on the 2-core EPYC)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model, shipped
from lart_mini.pipeline.rigid import RigidRefiner
from lart_mini.pipeline import via_rest as package
from lart_mini.pipeline.via_rest import RAMP, distance, rest_body, share
# beside this script
from via_rest_rounds import Parts, estimates

ROUNDS = (1, 2, 3, 4)
ALPHAS = (0.0, 0.4, 1.0)
TOPS = (0.8, 1.0)
#: the package's setting before: lart_small brings the target to rest itself
BEFORE = ("self", package.ROUNDS, package.UNPOSE_ALPHA, package.SHARE)
CHOICE_SAMPLES = {"small": 128, "smpl": 24}
OUT = Path(__file__).with_suffix(".md")


def key(setting) -> str:
    return " ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in setting)


def chains(model, unposer, target, refine, rest) -> dict:
    """{(who, u): [estimate after 1 .. 4 rounds, each (1, N2, 3)]}: lart_small as the package
    uses it ("self", u = UNPOSE_ALPHA), and the unposer at each u."""
    out = {("self", package.UNPOSE_ALPHA): estimates(model, target, refine, rest, package.UNPOSE_ALPHA, max(ROUNDS))}
    for u in ALPHAS:
        out["unposer", u] = estimates(unposer, target, refine, rest, u, max(ROUNDS))
    return out


def settings() -> list[tuple]:
    return [BEFORE] + [("unposer", r, u, top) for r in ROUNDS for u in ALPHAS for top in TOPS]


@torch.no_grad()
def answers(model, unposer, d, tg, refine, rest, wanted) -> tuple[dict, dict]:
    """({setting: the refined answer via rest (T, N2, 3)}, the chains) for each setting in `wanted`."""
    a = package.ANSWER_ALPHA
    direct = Parts(model, d, tg).answer(a)
    ests = chains(model, unposer, tg, refine, rest)
    via, out = {}, {}
    for who, rounds, u, top in wanted:
        est = ests[who, u][rounds - 1]
        if (who, rounds, u) not in via:
            via[who, rounds, u] = (Parts(model, d, est).answer(a), distance(est, tg))
        ans, dist = via[who, rounds, u]
        out[who, rounds, u, top] = refine((direct + share(dist, top, RAMP) * (ans - direct))[0])
    return out, ests


@torch.no_grad()
def study(model, unposer, resolution: str, samples: int) -> tuple[dict, dict]:
    """({key(setting): per-sample PMD (m^2)}, {(who, u, rounds): per posed sample PMD of the
    estimate against the true rest pose}) on the human's seen split, seed 1."""
    config = TripletConfig(split="seen", frames=3, length=samples, seed=1, target_resolution=resolution)
    ds = TripletDataset(config)
    # the same samples with the driving body at rest: their ground truth is the target at rest
    resting = TripletDataset(config, driving_rest_prob=1.0)
    rest, got, rested = rest_body("human"), {}, {}
    for i in range(samples):
        trip = ds.triplet(i)
        t = TripletDataset.tensors(trip)
        d, tg, gt = t["driving"][None], t["target"][None], t["ground_truth"]
        out, ests = answers(model, unposer, d, tg, RigidRefiner(tg[0], t["target_faces"]), rest, settings())
        for s, x in out.items():
            got.setdefault(key(s), []).append(float(pmd(x, gt)))
        if not trip.info["target_at_rest"]:
            truth = resting[i]["ground_truth"][:1]
            assert torch.equal(resting[i]["target"], t["target"])  # the same target, only the motion differs
            for (who, u), chain in ests.items():
                for r, e in enumerate(chain, 1):
                    rested.setdefault((who, u, r), []).append(float(pmd(e, truth)))
    return got, rested


def choose(candidate: str) -> None:
    torch.set_num_threads(2)
    start = time.time()
    model, _ = load_model(shipped("lart_small"))
    unposer, _ = load_model(Path(candidate))
    runs = {res: study(model, unposer, res, n) for res, n in CHOICE_SAMPLES.items()}
    means = {res: {k: float(np.mean(v)) for k, v in got.items()} for res, (got, _) in runs.items()}
    before = key(BEFORE)
    score = {k: np.mean([means[res][k] / means[res][before] for res in means]) for k in means["small"]}
    best = min(score, key=score.get)
    rested = {res: {k: float(np.mean(v)) for k, v in r.items()} for res, (_, r) in runs.items()}
    counts = {res: len(next(iter(r.values()))) for res, (_, r) in runs.items()}
    rest_rows = [f"| {'lart_small' if who_ == 'self' else 'unposer'} | {u_:g} | {r} | "
                 f"{rested['small'][who_, u_, r] * 1e4:.2f} | {rested['smpl'][who_, u_, r] * 1e4:.2f} |"
                 for who_, u_, r in rested["small"]]
    rows = [f"| {k.split()[0].replace('self', 'lart_small')} | {k.split()[1]} | {k.split()[2]} | {k.split()[3]} "
            f"| {means['small'][k] * 1e4:.3f} | {means['smpl'][k] * 1e4:.3f} | {score[k]:.3f}"
            f"{' (chosen)' if k == best else ''}{' (before)' if k == before else ''} |"
            for k in sorted(score, key=score.get)]
    text = ["# A model of its own for bringing the target to rest",
            "",
            f"`python benchmarks/unposer.py {candidate}`; torch {torch.__version__}, {torch.get_num_threads()} "
            f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. PMD x 1e-4. The human's seen split, "
            f"samples of seed 1 (not the release's): {CHOICE_SAMPLES['small']} at 1,200 target vertices, "
            f"{CHOICE_SAMPLES['smpl']} at 6,890.",
            "",
            f"## How far each gets: the estimate at rest against the target's true rest pose (posed targets: "
            f"{counts['small']} at 1,200, {counts['smpl']} at 6,890)",
            "",
            "Every round's estimate refined onto the target's own patches; u is the unposing's self-correction "
            f"alpha. lart_small at u = {package.UNPOSE_ALPHA:g}, {package.ROUNDS} rounds, is the package's setting before.",
            "",
            "| unposing model | u | rounds | PMD at 1,200 | PMD at 6,890 |",
            "|---|---|---|---|---|", *rest_rows,
            "",
            "## The choice",
            "",
            f"Every answer self-corrected (alpha {package.ANSWER_ALPHA:g}), via rest (ramp {RAMP}) and rigidly "
            "refined. Share: the answer via rest's share for a clearly posed target. Relative: the mean over the "
            "two resolutions of PMD over the setting before's. Sorted by it; the lowest is chosen.",
            "",
            "| unposing model | rounds | u | share | PMD at 1,200 | PMD at 6,890 | relative |",
            "|---|---|---|---|---|---|---|", *rows]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    choose(sys.argv[1])
