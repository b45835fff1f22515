"""A study: exploring motions whose DOF chains move as one (`explore_sync`) against the quadruped's head turn.

benchmarks/where_errors.md found the quadruped's head_turn error in a head left nearly
unturned (its part of PMD 0.87 of no motion's). head_turn turns neck1, neck2 and the head
together (0.45, 0.45 and 0.5 x the amplitude, in phase); every one of those DOFs' ranges is
in training (data_gen/COVERAGE.md), but an exploring motion moves each DOF on its own, so
their sum rarely gets large. `--chains` measures that on the training distribution itself
(`make_triplet`'s draws, no model): the share of frames whose summed turn exceeds a few
levels, for head_turn and for the training split with and without explore_sync.

Two fine-tunes of the shipped quadruped_small with its own recipe (explore_mild 0.75, three
targets in four posed, lr 1e-4 with both drops), fresh samples (seed 35), 2,000 steps x 4,
side by side on the 2-core EPYC at one thread each, differing only in explore_sync: 0 (the
control) and 0.5 (fixed before the runs). Configs and logs in explore_sync/. The rule, fixed
before the runs ended: the synchronised run is released as every quadruped pass was, by
benchmarks/init_mix.py on seed-1 seen samples (it ships if its chosen mix beats the start);
the control says how much of any change is the extra pass rather than the chains. The
unseen split (seed 0, the release's) is reported, never chosen on.

What it showed (session 35): the chains are rare in training (a summed turn over 0.6 rad in
3.2% of training frames, 64% of head_turn's; 6.7% with explore_sync 0.5), but training on
them does not make the head turn. The synchronised run does not ship (init_mix chose 0.75,
3.060 against the start's 3.039 on the seed-1 seen samples) and is worse than the control on
seen by 0.096 [0.06, 0.14]; reported only: head_turn 0.554 -> 0.519 of no motion against the
control, its neck and head still 0.85 of no motion's part (control 0.88), and even on
synchronised training motions the neck and head's own shape error is 0.64 of no motion's
(control 0.77). The head is left unturned where it was trained too (the neck and head are 167
of the 1,200 vertices): the gap lies in the model more than in the pose distribution.

Run: python benchmarks/explore_sync.py --chains            (numpy only, about 1 min)
     python benchmarks/explore_sync.py RUN_CONTROL RUN_SYNC (folders with last.pt; a few min)
Writes explore_sync/README.md (the chains part and the models part, each kept when the
other is rerun).
"""
from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset, make_triplet
from data_gen.domains import domain
from data_gen.motions import frame_times
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.network.losses import centre
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.inference import load_pretrained
# beside this script
from init_mix import per_sample_pmd, score_cells
from where_errors import QUADRUPED_REGIONS, joints_of, local_error, regions

OUT = Path(__file__).with_suffix("") / "README.md"
TURN = ("neck1.turn", "neck2.turn", "head.turn")
LEVELS = (0.3, 0.6, 0.9, 1.2)
SAMPLES = 2000


def summed_turns(config: TripletConfig, samples: int, family: str | None = None) -> np.ndarray:
    """|neck1.turn + neck2.turn + head.turn| (radians) of the driving motion in each frame of `samples` samples.

    family: keep only the samples of this family (None: all).
    """
    motion_type = type(domain("quadruped").sample_motion(np.random.default_rng(0)))
    out = []
    for i in range(samples):
        info = make_triplet(config, i).info
        if family is None or info["family"] == family:
            d = motion_type(info["family"], info["params"]).dofs(frame_times(config.frames, info["start"], config.frame_step))
            out.append(np.abs(sum(np.broadcast_to(d.get(k, 0.0), (config.frames,)) for k in TURN)))
    return np.concatenate(out)


def chains_part() -> list[str]:
    start = time.time()
    train = TripletConfig(split="train", domain="quadruped", explore_prob=0.5, explore_mild=0.75, target_rest_prob=0.25,
                          shuffle=False)
    unseen = TripletConfig(split="unseen", domain="quadruped", shuffle=False, length=SAMPLES)
    rows = {"head_turn (the unseen split's)": summed_turns(unseen, SAMPLES, "head_turn"),
            "training, explore_sync 0 (the shipped recipe)": summed_turns(train, SAMPLES),
            "training, explore_sync 0.5": summed_turns(replace(train, explore_sync=0.5), SAMPLES)}
    return ["## How often the neck and head turn far together", "",
            f"`python benchmarks/explore_sync.py --chains`; {(time.time() - start) / 60:.1f} min. Each frame of "
            f"{SAMPLES:,} samples (3-frame windows; training as the shipped quadruped recipe draws it, seed 0): the share of "
            "frames whose |neck1.turn + neck2.turn + head.turn| exceeds each level (radians).", "",
            "| motions | frames | " + " | ".join(f"> {x}" for x in LEVELS) + " |", "|---|---|" + "---|" * len(LEVELS),
            *[f"| {name} | {len(v)} | " + " | ".join(f"{np.mean(v > x):.1%}" for x in LEVELS) + " |" for name, v in rows.items()],
            ""]


@torch.no_grad()
def head_shares(model, samples: int = 128, validation: int = 48) -> tuple[float, float]:
    """The head's share of the turn the model misses: on head_turn and on synchronised training motions.

    Returns (head_turn: the neck and head's part of PMD over no motion's, on the unseen split's
    head_turn samples of seed 0; validation: the neck and head's own shape error over no
    motion's, on `validation` synchronised exploring motions of training identities, seed 99,
    explore_mild 0.75, a pose distribution no run here trained on sample for sample).
    """
    tmpl = domain("quadruped").template("small")
    head = QUADRUPED_REGIONS["head and neck"]
    out = []
    for config, keep in ((TripletConfig(split="unseen", domain="quadruped", length=samples), "head_turn"),
                         (TripletConfig(split="train", domain="quadruped", seed=99, length=validation, explore_prob=1.0,
                                        explore_mild=0.75, explore_sync=1.0, target_rest_prob=0.5), None)):
        ds, got = TripletDataset(config), []
        for i in range(config.length):
            t = ds.triplet(i)
            if keep is not None and t.info["family"] != keep:
                continue
            it = TripletDataset.tensors(t)
            pred = model(it["driving"][None], it["target"][None])[0]
            m = regions(joints_of(tmpl, t.target_perm, it["target_faces"])[0], tmpl.skeleton.names, {"h": head})["h"]
            gt, still = it["ground_truth"], it["target"][None].expand_as(it["ground_truth"])
            if keep is None:
                got.append((local_error(pred[:, m], gt[:, m]), local_error(still[:, m], gt[:, m])))
            else:  # as where_errors: each mesh centred on its bounding box, the head's part of the mean
                d2 = ((centre(pred) - centre(gt)) ** 2).mean(-1).mean(0)[m].sum()
                s2 = ((centre(still) - centre(gt)) ** 2).mean(-1).mean(0)[m].sum()
                got.append((d2.item(), s2.item()))
        a = np.mean(got, axis=0)
        out.append(a[0] / a[1])
    return out[0], out[1]


@torch.no_grad()
def models_part(runs: list[str]) -> list[str]:
    torch.set_num_threads(1)
    start = time.time()
    models = {"quadruped_small (the start)": load_pretrained("quadruped_small")}
    for label, run in zip(("control (explore_sync 0)", "explore_sync 0.5"), runs):
        models[label] = load_model(Path(run) / "last.pt")[0].eval()
    seen = {label: per_sample_pmd(m, 128, domain="quadruped") for label, m in models.items()}
    unseen = {label: evaluate(m, "unseen", domain="quadruped")["families"] for label, m in models.items()}
    heads = {label: head_shares(m) for label, m in models.items()}
    control = seen["control (explore_sync 0)"]
    ratio = lambda fam: fam["pmd"] / fam["no_motion_pmd"]  # noqa: E731
    return ["## The two fine-tunes (plain models, unmixed)", "",
            f"`python benchmarks/explore_sync.py {' '.join(runs)}`; torch {torch.__version__}, 1 thread, {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. PMD x 1e-4. Seen: the 128 seed-1 samples init_mix.py chooses on, "
            "the gain paired against the control. Unseen: the release's 128 seed-0 samples, each family's PMD and its "
            "ratio to no motion (reported, not chosen on). Head: on head_turn, the neck and head's part of PMD over no "
            "motion's (as benchmarks/where_errors.md); on 48 synchronised exploring motions of training identities (seed 99, "
            "explore_mild 0.75; reported, not chosen on), the neck and head's own shape error over no motion's.", "",
            "| model | seen PMD [95% CI] | gain over the control [95% CI] | samples better | head_turn | of no motion "
            "| gallop | of no motion | head on head_turn | head on synchronised motions |", "|---|---|---|---|---|---|---|---|---|---|",
            *[f"| {label} | {score_cells(seen[label], control)} {u['head_turn']['pmd'] * 1e4:.2f} | {ratio(u['head_turn']):.3f} | "
              f"{u['gallop']['pmd'] * 1e4:.2f} | {ratio(u['gallop']):.3f} | {heads[label][0]:.2f} | {heads[label][1]:.2f} |"
              for label, u in unseen.items()], ""]


def write(part: str, lines: list[str]) -> None:
    """Replace `part` ("chains" or "models") of OUT, keeping the other."""
    text = OUT.read_text() if OUT.exists() else ""
    parts = {"chains": "", "models": ""}
    for key, heading in (("chains", "## How often"), ("models", "## The two fine-tunes")):
        if heading in text:
            rest = text[text.index(heading):]
            other = "## The two fine-tunes" if key == "chains" else "## How often"
            parts[key] = rest[:rest.index(other)] if other in rest else rest
    parts[part] = "\n".join(lines) + "\n"
    head = ["# A study: DOF chains moving as one against the quadruped's head turn", "",
            *[line for para in __doc__.split("\n\n")[1:4] for line in (para, "")]]
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text("\n".join(head) + "\n" + parts["chains"].rstrip("\n") + "\n\n" + parts["models"])
    print("\n".join(lines))


if __name__ == "__main__":
    if sys.argv[1:] == ["--chains"]:
        write("chains", chains_part())
    elif len(sys.argv) == 3:
        write("models", models_part(sys.argv[1:]))
    else:
        sys.exit("usage: python benchmarks/explore_sync.py --chains | RUN_CONTROL RUN_SYNC")
