"""The quadruped's regions turned as the motion asks? Then two longer fine-tunes, and the rule that chose between them.

Measured first (`--turns`): for each body region (the template's skinning: a vertex belongs
to its strongest joint), the rotation that best turns the region's vertices of the target as
given onto the truth (Kabsch, each side centred on its mean) is what the motion needs, the one
onto the answer is what the model made. Their rotation vectors n and a give the share made,
sum(n . a) / sum(|n|^2) (1: all of it, 0: none), and the error |a - n| (degrees; rotation
vectors subtracted, close to the angle between the two turns for turns of this size). Scored:
the shipped quadruped_small and lart_small (plain, one forward pass) on exploring motions of
their own training distribution (training identities, every DOF through its whole range,
explore_mild 0, targets at rest half the time, seed 99), and the quadruped's best setting on
its unseen families (release samples, seed 0: reported, never chosen on).

Then (`--choose`): two fine-tunes of the shipped quadruped_small, side by side at one thread
each, 7,000 steps x 4 (its recipe's lr 1e-4 with both drops), fresh samples (seed 37):
runs/s37/qlong, the shipped recipe (explore_prob 0.5, explore_mild 0.75, targets at rest one in
four), and runs/s37/qexplore, more exploring motions (explore_prob 0.8, half of them full
range: explore_mild 0.5). The rule, fixed before the runs:

- candidates: each run at init_mix w in {0, 0.25, 0.5, 0.75} (`weight_mix.released_model`);
- validation, never the unseen split nor the release's seed-0 samples: S, 128 seen samples of
  seed 1 (init_mix.py's), and X, 128 exploring motions on training identities (seed 99,
  explore_prob 1, explore_mild 0: every DOF through its whole range, what the training source
  is for; targets at rest one in four);
- score: the plain model's PMD, r = (S / S_start + X / X_start) / 2;
- the lowest r ships if r < 0.98 and its S <= 1.02 x S_start; otherwise nothing ships.

Session 38 ran the same rule (runs/s38/RULE.md) on two 5,000-step x 4 fine-tunes at lr 3e-4 (both
drops), fresh samples (seed 38), otherwise the shipped recipe: runs/s38/qlr from the shipped
quadruped_small, and runs/s38/qhuman from lart_small (the human: the same network config), after
benchmarks/head_attention.md found the quadruped's attention no correspondence and the human's a
soft one. The start the ratios use is the first run's init_from (qlr's: the shipped quadruped);
qhuman's w > 0 candidates mix in lart_small's weights.

The release evaluation of a shipped choice, best setting and paired with the model it replaced,
is `python benchmarks/explore_mild.py --quadruped --before NAME`.

Run: python benchmarks/quadruped_longer.py --turns | --choose RUN [RUN ...]
Appends to benchmarks/quadruped_longer.md.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.evaluation import bootstrap_ci
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.via_rest import rest_body
from lart_mini.pipeline.weight_mix import released_model, run_start

# beside this script
from explore_mild import QUADRUPED_BEST
from init_mix import GRID, config_pmd
from release_pairs import append as append_lines
from where_errors import HUMAN_REGIONS, QUADRUPED_REGIONS, joints_of, regions, segment_rotation

OUT = Path(__file__).with_suffix(".md")
SAMPLES = 128


def explore_config(dom: str, length: int, target_rest_prob: float) -> TripletConfig:
    """Exploring motions of `dom`'s training distribution, every DOF through its whole range, seed 99."""
    return TripletConfig(split="train", domain=dom, seed=99, length=length, explore_prob=1.0, explore_mild=0.0,
                         target_rest_prob=target_rest_prob)


@torch.no_grad()
def region_turns(ds: TripletDataset, answer, table: dict) -> dict:
    """(family, region) -> (needed rotation vectors (n, 3), made ones (n, 3)), one row per frame.

    answer(tensors) gives the answer (T, N2, 3) for a sample's `TripletDataset.tensors`.
    """
    tmpl, got = domain(ds.config.domain).template(ds.config.target_resolution), {}
    for i in range(len(ds)):
        t = ds.triplet(i)
        it = TripletDataset.tensors(t)
        q, gt = it["target"].double().numpy(), it["ground_truth"].double().numpy()
        p = answer(it).double().numpy()
        vertex = joints_of(tmpl, t.target_perm, it["target_faces"])[0]
        family = t.info["family"] if ds.config.split != "train" else "exploring"
        for name, m in regions(vertex, tmpl.skeleton.names, table).items():
            m = m.numpy()
            for f in range(len(gt)):
                need = Rotation.from_matrix(segment_rotation(q[m], gt[f][m])).as_rotvec()
                made = Rotation.from_matrix(segment_rotation(q[m], p[f][m])).as_rotvec()
                rows = got.setdefault((family, name), ([], []))
                rows[0].append(need)
                rows[1].append(made)
    return {k: (np.array(n), np.array(a)) for k, (n, a) in got.items()}


def turn_rows(label: str, turns: dict) -> list[str]:
    rows = []
    for (family, name), (n, a) in sorted(turns.items()):
        share = (n * a).sum() / max((n * n).sum(), 1e-30)
        rows.append(f"| {label} | {family} | {name} | {len(n)} | {np.degrees(np.linalg.norm(n, axis=1)).mean():.1f} | "
                    f"{np.degrees(np.linalg.norm(a - n, axis=1)).mean():.1f} | {share:.2f} |")
    return rows


def turns(threads: int = 2, samples: int = 48) -> None:
    torch.set_num_threads(threads)
    start = time.time()
    rows = []
    for dom, name, table in (("human", "lart_small", HUMAN_REGIONS), ("quadruped", "quadruped_small", QUADRUPED_REGIONS)):
        model = load_pretrained(name)
        ds = TripletDataset(explore_config(dom, samples, 0.5))
        rows += turn_rows(f"{name}, plain", region_turns(ds, lambda it: model(it["driving"][None], it["target"][None])[0],
                                                         table))
    model, scale, rest = load_pretrained("quadruped_small"), domain("quadruped").scale, rest_body("quadruped")

    def best(it):
        return transfer(model, it["driving"], it["target"], scale=scale, rest=rest, target_faces=it["target_faces"],
                        driving_faces=it["driving_faces"], **QUADRUPED_BEST)

    ds = TripletDataset(TripletConfig(split="unseen", domain="quadruped", seed=0, length=samples))
    rows += turn_rows("quadruped_small, best setting", region_turns(ds, best, QUADRUPED_REGIONS))
    append_lines(OUT, title() + [
        "## Each region's turn: needed, and the share the model made", "",
        f"`python benchmarks/quadruped_longer.py --turns`; torch {torch.__version__}, {threads} threads, {cpu_model()}, "
        f"{(time.time() - start) / 60:.1f} min. {samples} samples a set: exploring motions of each domain's training "
        "distribution (training identities, every DOF through its whole range, targets at rest half the time, seed 99), "
        "and the quadruped's unseen split (the release's seed-0 samples: reported only), its best setting (via rest, "
        "driving-corrected). Per frame and region: the turn the region needs (target as given -> truth), the error "
        "of the one made (target -> answer), in degrees, and the share of the needed turn made.", "",
        "| model | family | region | frames | needed (deg) | error (deg) | share made |",
        "|---|---|---|---|---|---|---|", *rows, ""])


def choose(runs: list[Path], threads: int = 2) -> None:
    torch.set_num_threads(threads)
    start = time.time()
    sets = {"S": TripletConfig(split="seen", domain="quadruped", seed=1, length=SAMPLES),
            "X": explore_config("quadruped", SAMPLES, 0.25)}
    scores, first = {}, None
    for run in runs:
        for w in GRID:
            model, saved, tc = released_model(run / "last.pt", w)
            scores[(run.name, w)] = {k: config_pmd(model.eval(), c) for k, c in sets.items()}
            first = first or (tc, saved)
            print(run.name, w, {k: v.mean() * 1e4 for k, v in scores[(run.name, w)].items()}, flush=True)
    tc, saved = first
    base, _ = load_model(run_start(tc.init_from, saved["metrics"].get("init_from_sha256")))
    base = {k: config_pmd(base.eval(), c) for k, c in sets.items()}
    ratio = {key: (s["S"].mean() / base["S"].mean() + s["X"].mean() / base["X"].mean()) / 2 for key, s in scores.items()}
    best = min(ratio, key=ratio.get)
    ships = ratio[best] < 0.98 and scores[best]["S"].mean() <= 1.02 * base["S"].mean()

    def cells(s):
        out = []
        for k in ("S", "X"):
            v = s[k] * 1e4
            lo, hi = bootstrap_ci(v)
            gain = (base[k] - s[k]) * 1e4
            glo, ghi = bootstrap_ci(gain)
            out.append(f"{v.mean():.3f} [{lo:.2f}, {hi:.2f}] | {gain.mean():+.3f} [{glo:+.2f}, {ghi:+.2f}]")
        return " | ".join(out)

    rows = [f"| the start, {tc.init_from} | - | {cells(base)} | 1.000 |"]
    rows += [f"| {run} | {w} | {cells(scores[(run, w)])} | {ratio[(run, w)]:.3f} |" for run, w in scores]
    append_lines(OUT, title() + [
        f"## The choice between {', '.join(r.parent.name + '/' + r.name for r in runs)}", "",
        f"`python benchmarks/quadruped_longer.py --choose {' '.join(str(r) for r in runs)}`; torch {torch.__version__}, "
        f"{threads} threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. The plain model's PMD x 1e-4 "
        f"[95% bootstrap interval] on S ({SAMPLES} seen samples of seed 1) and X ({SAMPLES} exploring motions on "
        "training identities, whole ranges, seed 99), the paired gain over the start [95% interval], and r, the mean "
        "of the two ratios to the start.", "",
        "| run | init_mix | S | gain on S | X | gain on X | r |", "|---|---|---|---|---|---|---|", *rows, "",
        f"Lowest r: **{best[0]} at init_mix {best[1]}** (r = {ratio[best]:.3f}); "
        + ("it passes the rule (r < 0.98, S within 1.02 x the start's): it ships." if ships else
           "it does not pass the rule (r < 0.98 and S within 1.02 x the start's): nothing ships."), ""])


def title() -> list[str]:
    """The record's head, for a fresh file."""
    return [] if OUT.exists() else ["# The quadruped: each region's turn, and two longer fine-tunes", "",
            "`benchmarks/quadruped_longer.py` (its docstring gives the measurement, the runs and the rule).", ""]


if __name__ == "__main__":
    if sys.argv[1] == "--turns":
        turns()
    elif sys.argv[1] == "--choose":
        choose([Path(a) for a in sys.argv[2:]])
    else:
        raise SystemExit(__doc__)
