"""A model of its own for driving targets at rest: a choice on the seen split, then the release.

Via rest, the package's answer onto a posed target is mostly (a share of 0.8) the transfer
onto its estimate at rest, and a target at rest gets the plain answer: either way the
answering model mostly drives a body at rest. lart_small was fine-tuned with nine targets in
ten posed; `configs/rest_driver_small.json` fine-tunes it on targets at rest alone
(`target_rest_prob` 1; 4,000 steps x 4 at 5e-5, about 20 min on the 2-core EPYC). The target
is still brought to rest by lart_small (4 rounds, self-corrected at alpha 1). This script

1. chooses, by a rule written here before the run ended: on the human's seen split, on samples
   that are not the release's (seed 1), every answer self-corrected, via rest and rigidly
   refined (the package's best combination), of which model answers onto the target as it is
   ("direct") and which onto its estimate at rest ("via"; each lart_small or the rest driver),
   the answers' self-correction alpha a (0, 0.25) and the share for a clearly posed target
   (0.8, 1), the setting whose mean over 1,200 (128 samples) and 6,890 (24) target vertices of
   PMD relative to the package's setting (lart_small for both, a = 0.25, share 0.8) is lowest.
   Writes `rest_driver.md` and the choice to `rest_driver.json`.
2. (`--release CHECKPOINT`) reports the choice beside the package's setting on the release
   evaluation's samples (128 per split, seed 0) and on the 6,890-vertex target (32 seen
   samples): PMD, the paired gain with its 95% bootstrap interval, posed targets and targets
   at rest, the face-normal error, each family's ratio to no motion. Appends to `rest_driver.md`.
3. (`--package`) runs the shipped rest driver through the package: the target bodies that are
   not the template's own (`evaluate_bodies`, 32 seen samples each) and the cost in
   `transfer`. Appends to `rest_driver.md`.

The unseen split and the release figures are reported, never chosen on.

Run: python benchmarks/rest_driver.py runs/rest_driver_small/last.pt; then
     python benchmarks/rest_driver.py --release runs/rest_driver_small/last.pt; then, with the
     driver released as lart_mini/checkpoints/rest_driver_small.pt, python benchmarks/rest_driver.py --package
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model, shipped
from lart_mini.pipeline.release import evaluate_bodies
from lart_mini.pipeline.rigid import RigidRefiner
from lart_mini.pipeline import via_rest as package
from lart_mini.pipeline.via_rest import RAMP, distance, rest_body, share
# beside this script
from release_pairs import cost_rows, paired_release, paired_rows
from via_rest_rounds import Parts, estimates

MODELS = ("lart_small", "driver")
ALPHAS = (0.0, 0.25)
TOPS = (0.8, 1.0)
#: the package's setting: lart_small answers both ways
BEFORE = ("lart_small", "lart_small", package.ANSWER_ALPHA, package.SHARE)
CHOICE_SAMPLES = {"small": 128, "smpl": 24}
RELEASE_SAMPLES, SMPL_SAMPLES = 128, 32
OUT = Path(__file__).with_suffix(".md")
CHOICE = Path(__file__).with_suffix(".json")


def key(setting) -> str:
    return " ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in setting)


def settings() -> list[tuple]:
    return [(d, v, a, top) for d in MODELS for v in MODELS for a in ALPHAS for top in TOPS]


@torch.no_grad()
def answers(models: dict, d, tg, refine, rest, wanted) -> dict:
    """{setting: the refined answer via rest (T, N2, 3)} for each (direct, via, a, top) in `wanted`;
    the target brought to rest as the package does (lart_small, ROUNDS rounds, UNPOSE_ALPHA)."""
    est = estimates(models["lart_small"], tg, refine, rest, package.UNPOSE_ALPHA, package.ROUNDS)[-1]
    dist = distance(est, tg)
    direct = {name: Parts(models[name], d, tg) for name in {s[0] for s in wanted}}
    via = {name: Parts(models[name], d, est) for name in {s[1] for s in wanted}}
    out = {}
    for dn, vn, a, top in wanted:
        ans = direct[dn].answer(a)
        out[dn, vn, a, top] = refine((ans + share(dist, top, RAMP) * (via[vn].answer(a) - ans))[0])
    return out


@torch.no_grad()
def grid(models, resolution: str, samples: int) -> dict[str, list[float]]:
    """{key(setting): per-sample PMD (m^2)} on the human's seen split, seed 1."""
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=samples, seed=1, target_resolution=resolution))
    rest, got = rest_body("human"), {}
    for i in range(samples):
        t = TripletDataset.tensors(ds.triplet(i))
        d, tg, gt = t["driving"][None], t["target"][None], t["ground_truth"]
        for s, x in answers(models, d, tg, RigidRefiner(tg[0], t["target_faces"]), rest, settings()).items():
            got.setdefault(key(s), []).append(float(pmd(x, gt)))
    return got


def load(candidate: str) -> dict:
    return {"lart_small": load_model(shipped("lart_small"))[0], "driver": load_model(Path(candidate))[0]}


def choose(candidate: str) -> None:
    torch.set_num_threads(2)
    start = time.time()
    models = load(candidate)
    means = {res: {k: float(np.mean(v)) for k, v in grid(models, res, n).items()} for res, n in CHOICE_SAMPLES.items()}
    before = key(BEFORE)
    score = {k: np.mean([means[res][k] / means[res][before] for res in means]) for k in means["small"]}
    best = min(score, key=score.get)
    dn, vn, a, top = best.split()
    CHOICE.write_text(json.dumps({"candidate": candidate, "direct": dn, "via": vn, "a": float(a),
                                  "top": float(top)}) + "\n")
    rows = [f"| {' | '.join(k.split())} | {means['small'][k] * 1e4:.3f} | {means['smpl'][k] * 1e4:.3f} "
            f"| {score[k]:.3f}{' (chosen)' if k == best else ''}{' (before)' if k == before else ''} |"
            for k in sorted(score, key=score.get)]
    text = ["# A model of its own for driving targets at rest",
            "",
            f"`python benchmarks/rest_driver.py {candidate}`; torch {torch.__version__}, {torch.get_num_threads()} "
            f"threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. PMD x 1e-4. The human's seen split, "
            f"samples of seed 1 (not the release's): {CHOICE_SAMPLES['small']} at 1,200 target vertices, "
            f"{CHOICE_SAMPLES['smpl']} at 6,890.",
            "",
            "Every answer self-corrected (alpha a), via rest (the target brought to rest by lart_small, "
            f"{package.ROUNDS} rounds at alpha {package.UNPOSE_ALPHA:g}; ramp {RAMP}) and rigidly refined. Direct: "
            "the model answering onto the target as it is; via: onto its estimate at rest (driver: the rest "
            "driver); share: the answer via rest's share for a clearly posed target. Relative: the mean over the "
            "two resolutions of PMD over the package's setting. Sorted by it; the lowest is chosen.",
            "",
            "| direct | via | a | share | PMD at 1,200 | PMD at 6,890 | relative |",
            "|---|---|---|---|---|---|---|", *rows]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


def release_rows(models, split: str, samples: int, resolution: str, chosen) -> list[dict]:
    """Per sample: family, target kind, no-motion PMD, PMD and normals of the package's setting and the choice."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=0, target_resolution=resolution))
    return paired_rows(ds, rest_body("human"), lambda *args: answers(models, *args), BEFORE, chosen)


def release(candidate: str) -> None:
    torch.set_num_threads(2)
    start = time.time()
    c = json.loads(CHOICE.read_text())
    chosen = (c["direct"], c["via"], c["a"], c["top"])
    models = load(candidate)
    summary, families, _ = paired_release(
        (("seen", RELEASE_SAMPLES, "small"), ("unseen", RELEASE_SAMPLES, "small"), ("seen", SMPL_SAMPLES, "smpl")),
        lambda split, samples, resolution: release_rows(models, split, samples, resolution, chosen))
    text = ["", f"## Release: the choice (direct {chosen[0]}, via {chosen[1]}, a = {chosen[2]:g}, share "
            f"{chosen[3]:g}) against the package's setting", "",
            f"`python benchmarks/rest_driver.py --release {candidate}`; {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. The release evaluation's samples (seed 0); every answer "
            "self-corrected, via rest and rigidly refined. Gain: before - choice, its 95% bootstrap interval, "
            "samples better.",
            "",
            "| split | samples | before | choice | gain | posed | at rest | normals (deg) |",
            "|---|---|---|---|---|---|---|---|", *summary,
            "", "| family | samples | before / no motion | choice / no motion |", "|---|---|---|---|", *families]
    with OUT.open("a") as fh:
        fh.write("\n".join(text) + "\n")
    print("\n".join(text))


def package_rows() -> None:
    """The shipped rest driver through the package (`evaluate_bodies`, `transfer`): the target bodies
    and the cost, appended to `rest_driver.md`."""
    torch.set_num_threads(2)
    start = time.time()
    model, driver = load_model(shipped("lart_small"))[0], load_model(shipped(package.REST_DRIVER))[0]
    how = {"self_correct": True, "via_rest": True, "rigid": True}
    bodies = evaluate_bodies(model, samples=SMPL_SAMPLES, rest_driver=driver, **how)
    rows = [f"| {name} | {r['pmd'] * 1e4:.2f} | {r['no_motion_pmd'] * 1e4:.2f} | {r['pmd'] / r['no_motion_pmd']:.3f} "
            f"| {r['normal_error_deg']:.1f} |" for name, r in bodies.items()]
    costs = cost_rows(model, rest_driver=driver, **how)
    text = ["", f"## Through the package: `transfer(..., self_correct=True, via_rest=True, rigid=True, "
            f"rest_driver=load_pretrained(\"{package.REST_DRIVER}\"))`", "",
            f"`python benchmarks/rest_driver.py --package`; {cpu_model()}, {(time.time() - start) / 60:.1f} min.", "",
            f"Target bodies that are not the template's own ({SMPL_SAMPLES} seen samples each, seed 0, as "
            "`lart-mini release`; `evaluate_bodies`):", "",
            "| body | PMD | no motion | ratio | normals (deg) |", "|---|---|---|---|---|", *rows, "",
            "Cost, ms per output frame of `transfer` (30 SMPL-sized frames onto a posed target), plain lart_small "
            "against the option, timed in turns:", "",
            "| N2 | plain | with the option | ratio |", "|---|---|---|---|", *costs]
    with OUT.open("a") as fh:
        fh.write("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    if sys.argv[1:2] == ["--release"]:
        release(sys.argv[2])
    elif sys.argv[1:2] == ["--package"]:
        package_rows()
    else:
        choose(sys.argv[1])
