"""Bringing a target to rest in more than one round, and how hard to self-correct each: a grid, then a choice.

`via_rest` asks the model to bring a posed target to rest (the domain's template at rest as
the driving sequence), self-corrected and rigidly refined. The estimate is still not at rest:
the model undoes only part of a pose it sees on the target. So the estimate can be brought to
rest again, from where it stands (a round: the same unposing, onto the last estimate; every
round's answer refined onto the *target's* own patches, as it is a deformation of the target).
This script

1. measures, on the human's seen split, on samples that are not the release's (seed 1),
   every answer via rest and rigidly refined (the package's best combination): rounds 1-4,
   the unposer's self-correction alpha u (0.4, the package's before; 1.0; 1.5), the answer's
   alpha a (0, 0.25, 0.4) and the share for a clearly posed target (0.8, 1.0), at 1,200 (128
   samples) and 6,890 (24) target vertices. The choice is made by rule, here: the setting
   whose mean over the two resolutions of PMD relative to the package's setting before
   (1 round, u = a = 0.4, share 0.8) is lowest. Writes `via_rest_rounds.md` and the choice to
   `via_rest_rounds.json`.
2. (`--release`) reports the choice beside the package's setting before on the release
   evaluation's samples (128 per split, seed 0) for each shipped checkpoint, and on the
   human's 6,890-vertex target (32 seen samples): PMD, the paired gain with its 95% bootstrap
   interval, posed targets and targets at rest, the face-normal error, each family's ratio to
   no motion. Appends to `via_rest_rounds.md`.

The unseen split, the other domains and the 6,890-vertex release figures are reported, never
chosen on.

Run: python benchmarks/via_rest_rounds.py; then python benchmarks/via_rest_rounds.py --release
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset, make_triplet
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import domain_of, load_model, shipped
from lart_mini.pipeline.rigid import RigidRefiner
from lart_mini.pipeline.self_correct import AnchorFrames, self_error
from lart_mini.pipeline import via_rest as package
from lart_mini.pipeline.via_rest import RAMP, distance, rest_body, share
# benchmarks/release_pairs.py, beside this script
from release_pairs import body_pairs, cost_rows, family_rows, paired_rows, summary_row

ROUNDS = (1, 2, 3, 4)
UNPOSER_ALPHAS = (0.4, 1.0, 1.5)
ANSWER_ALPHAS = (0.0, 0.25, 0.4)
TOPS = (0.8, 1.0)
BEFORE = {"rounds": 1, "u": 0.4, "a": 0.4, "top": 0.8}  # the package's setting before this study
CHOICE_SAMPLES = {"small": 128, "smpl": 24}
RELEASE_SAMPLES, SMPL_SAMPLES = 128, 32
COST_FRAMES, COST_ROUNDS = 30, 3
OUT = Path(__file__).with_suffix(".md")
CHOICE = Path(__file__).with_suffix(".json")


class Parts:
    """One model's answers for a driving sequence, split so every alpha costs nothing more.

    The self-corrected answer with alpha is `plain - alpha * correction`
    (`lart_mini.pipeline.self_correct`: the correction is the self-transfer error, turned by
    each vertex's rotation into the answer's pose), so both are computed once.
    """

    def __init__(self, model, driving: torch.Tensor, target: torch.Tensor) -> None:
        self.plain = model(driving, target)  # (1, T, N2, 3)
        self.correction = AnchorFrames(target).rotate(self.plain, self_error(model, target, 3))

    def answer(self, alpha: float) -> torch.Tensor:
        return self.plain - alpha * self.correction


def estimates(model, target: torch.Tensor, refine, rest: torch.Tensor, u: float, rounds: int) -> list[torch.Tensor]:
    """The target brought to rest in 1 ... `rounds` rounds (unposer alpha u): a list of (1, N2, 3)."""
    still = rest[None, None].expand(1, 3, -1, -1).contiguous()
    out, current = [], target
    for _ in range(rounds):
        current = refine(Parts(model, still, current).answer(u).mean(dim=1))  # (1, N2, 3)
        out.append(current)
    return out


def answers(model, d, tg, refine, rest, settings) -> dict:
    """{setting: the refined answer via rest (T, N2, 3)} for each (rounds, u, a, top) in `settings`."""
    direct = Parts(model, d, tg)
    chains = {u: estimates(model, tg, refine, rest, u, max(r for r, uu, _, _ in settings if uu == u))
              for u in {u for _, u, _, _ in settings}}
    via = {}
    out = {}
    for rounds, u, a, top in settings:
        est = chains[u][rounds - 1]
        if (rounds, u) not in via:
            via[rounds, u] = (Parts(model, d, est), distance(est, tg))
        parts, dist = via[rounds, u]
        ans = direct.answer(a)
        out[rounds, u, a, top] = refine((ans + share(dist, top, RAMP) * (parts.answer(a) - ans))[0])
    return out


def key(setting) -> str:
    rounds, u, a, top = setting
    return f"{rounds} {u:g} {a:g} {top:g}"


@torch.no_grad()
def grid(model, resolution: str, samples: int) -> dict[str, list[float]]:
    """{key(setting): per-sample PMD (m^2)} on the human's seen split, seed 1."""
    ds = TripletDataset(TripletConfig(split="seen", frames=3, length=samples, seed=1, target_resolution=resolution))
    settings = [(r, u, a, top) for r in ROUNDS for u in UNPOSER_ALPHAS for a in ANSWER_ALPHAS for top in TOPS]
    rest, got = rest_body("human"), {}
    for i in range(samples):
        t = TripletDataset.tensors(ds.triplet(i))
        d, tg, gt = t["driving"][None], t["target"][None], t["ground_truth"]
        for s, x in answers(model, d, tg, RigidRefiner(tg[0], t["target_faces"]), rest, settings).items():
            got.setdefault(key(s), []).append(float(pmd(x, gt)))
    return got


def choose() -> None:
    torch.set_num_threads(2)
    start = time.time()
    model, _ = load_model(shipped("lart_small"))
    means = {res: {k: float(np.mean(v)) for k, v in grid(model, res, n).items()} for res, n in CHOICE_SAMPLES.items()}
    before = key(tuple(BEFORE.values()))
    score = {k: np.mean([means[res][k] / means[res][before] for res in means]) for k in means["small"]}
    best = min(score, key=score.get)
    rounds, u, a, top = best.split()
    CHOICE.write_text(json.dumps({"rounds": int(rounds), "u": float(u), "a": float(a), "top": float(top)}) + "\n")
    rows = [f"| {k.split()[0]} | {k.split()[1]} | {k.split()[2]} | {k.split()[3]} | {means['small'][k] * 1e4:.3f} "
            f"| {means['smpl'][k] * 1e4:.3f} | {score[k]:.3f}{' (chosen)' if k == best else ''}"
            f"{' (before)' if k == before else ''} |" for k in sorted(score, key=score.get)]
    text = ["# Via rest in rounds: the target brought to rest more than once, and how hard each round self-corrects",
            "",
            f"`python benchmarks/via_rest_rounds.py`; torch {torch.__version__}, {torch.get_num_threads()} threads, "
            f"{cpu_model()}, {(time.time() - start) / 60:.1f} min. PMD x 1e-4.",
            "",
            f"The choice, lart_small on the seen split's samples of seed 1 (not the release's): "
            f"{CHOICE_SAMPLES['small']} samples at 1,200 target vertices, {CHOICE_SAMPLES['smpl']} at 6,890; every "
            f"answer via rest (ramp {RAMP}) and rigidly refined. Rounds: how many times the target is brought to "
            "rest; u: the unposer's self-correction alpha; a: the answer's; share: the answer via rest's share for "
            "a clearly posed target. Relative: the mean over the two resolutions of PMD over the setting before's "
            "(1 round, u = a = 0.4, share 0.8). Sorted by it; the lowest is chosen.",
            "",
            "| rounds | u | a | share | PMD at 1,200 | PMD at 6,890 | relative |",
            "|---|---|---|---|---|---|---|", *rows]
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


def release_rows(model, domain: str, split: str, samples: int, resolution: str, chosen) -> list[dict]:
    """Per sample: family, target kind, no-motion PMD, PMD and normals of the setting before and the choice."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=0, domain=domain,
                                      target_resolution=resolution))
    return paired_rows(ds, rest_body(domain), lambda *args: answers(model, *args), tuple(BEFORE.values()), chosen)


def release(names: list[str]) -> None:
    torch.set_num_threads(2)
    start = time.time()
    c = json.loads(CHOICE.read_text())
    chosen = (c["rounds"], c["u"], c["a"], c["top"])
    # the bodies and the cost go through the package (evaluate, transfer): it must hold the choice
    assert chosen == (package.ROUNDS, package.UNPOSE_ALPHA, package.ANSWER_ALPHA, package.SHARE), \
        "set lart_mini/pipeline/via_rest.py's ROUNDS, UNPOSE_ALPHA, ANSWER_ALPHA and SHARE to the choice first"
    summaries, families, bodies, costs = [], [], [], []
    for name in names:
        model, payload = load_model(shipped(name))
        domain = domain_of(payload)
        cases = [(split, RELEASE_SAMPLES, "small") for split in ("seen", "unseen")]
        if domain == "human":
            cases.append(("seen", SMPL_SAMPLES, "smpl"))
        for split, samples, resolution in cases:
            rows = release_rows(model, domain, split, samples, resolution, chosen)
            label = f"{name} {split}" + (", 6,890-vertex target" if resolution == "smpl" else "")
            summaries.append(summary_row(label, rows))
            if resolution == "small":
                families += family_rows(label, rows, ("before", "chosen"))
            print(summaries[-1], flush=True)
        if domain == "human":
            # the 6,890-vertex target is above, beside the setting before
            for label, plain, now in body_pairs(model, name, smpl=False, self_correct=True, via_rest=True, rigid=True):
                bodies.append(f"| {label} | {plain['pmd'] * 1e4:.2f} | {now['pmd'] * 1e4:.2f} "
                              f"| {now['pmd'] / now['no_motion_pmd']:.3f} | {now['normal_error_deg']:.1f} |")
            posed = next(i for i in range(64)
                         if not make_triplet(TripletConfig(split="seen", frames=COST_FRAMES), i).info["target_at_rest"])
            costs = cost_rows(model, COST_FRAMES, COST_ROUNDS, index=posed, via_rest=True)
    text = ["",
            f"`python benchmarks/via_rest_rounds.py --release {' '.join(names)}`; torch {torch.__version__}, "
            f"{torch.get_num_threads()} threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min.",
            "",
            f"The choice ({c['rounds']} rounds, u = {c['u']:g}, a = {c['a']:g}, share {c['top']:g}) against the setting "
            "before (1 round, u = a = 0.4, share 0.8) on the release evaluation's samples (seed 0), every answer "
            "via rest and rigidly refined. Gain: per sample, before - chosen, mean [95% bootstrap interval], "
            "samples better; posed targets and targets at rest: PMD before -> chosen; normals: mean face-normal "
            "error, degrees.",
            "",
            "| checkpoint, split | samples | before | chosen | gain | posed targets | targets at rest | normals |",
            "|---|---|---|---|---|---|---|---|", *summaries,
            "",
            "Each family's PMD over its no-motion PMD, before and chosen:",
            "",
            "| checkpoint, split: family | samples | before | chosen |", "|---|---|---|---|", *families]
    if bodies:
        text += ["", f"Target bodies that are not the template's own (seen split, {SMPL_SAMPLES} samples; plain from "
                 "eval.json), through `evaluate(self_correct=True, via_rest=True, rigid=True)`, the package's setting "
                 "now (the setting before: benchmarks/via_rest.md's last body column):", "",
                 "| target body | plain | chosen | ratio to no motion | normals (degrees) |", "|---|---|---|---|---|",
                 *bodies]
    if costs:
        text += ["", f"What via rest costs now, `transfer` of {COST_FRAMES} SMPL-sized driving frames (N1 = 6,890) "
                 f"onto a posed target, ms per output frame, medians of {COST_ROUNDS} rounds in turns:", "",
                 "| N2 | plain | via rest | ratio |", "|---|---|---|---|", *costs]
    with OUT.open("a") as f:
        f.write("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    if sys.argv[1:2] == ["--release"]:
        release(sys.argv[2:] or ["lart_small", "quadruped_small", "hand_small"])
    else:
        choose()
