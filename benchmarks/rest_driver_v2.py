"""Two more rest drivers: a longer one for the human, a first one for the quadruped; choices, then releases.

`rest_driver_small` (benchmarks/rest_driver.md) is lart_small fine-tuned on targets at rest
alone; via rest it gives the answers onto the target and onto its estimate at rest, and it
bought the human -7% on seen and -17% on unseen in a fine-tune of 20 minutes. Two candidates
follow from it, trained side by side on one core each (about 25 min):

- `rest_driver_small_v2` (configs/rest_driver_small_v2.json): rest_driver_small fine-tuned 4,000
  more steps x 4 on fresh samples, its own recipe (a longer driver).
- `quadruped_rest_driver_small` (configs/quadruped_rest_driver_small.json): quadruped_small
  fine-tuned on targets at rest alone with the human driver's recipe. Via rest alone did
  nothing for the quadruped (seen 4.30 -> 4.32), whose error on unseen families is mostly
  onto targets at rest (0.77 of no motion, against 0.46 onto posed targets): that is the
  part a rest driver answers.

The choices, by rules written here before the runs ended, on seen samples that are not the
release's (seed 1); every score the package's own `transfer`:

1. human (`--human CANDIDATE`): the package's setting (self-corrected, via rest, rigidly
   refined, rest_driver_small answering) against the same with the candidate answering. The
   candidate is taken if its mean over 1,200 (128 samples) and 6,890 (24) target vertices of
   PMD relative to the package's setting is below 1.
2. quadruped (`--quadruped CANDIDATE`): of plain, rigidly refined, self-corrected + via rest
   (+ rigid, or the answer not refined) with quadruped_small answering itself, and the same with
   the candidate answering, the setting with the lowest PMD (128 samples at 1,200 target vertices; the quadruped has no
   other body).

Each writes its table and choice to `rest_driver_v2.md` / `.json`; `--release human|quadruped`
then reports the choice against the setting before (the human: the package's; the quadruped:
plain, the figures its README row gives) on the release evaluation's samples (seed 0, 128 per
split; the human also 32 onto the 6,890-vertex target): PMD, the paired gain with its 95%
bootstrap interval, posed targets and targets at rest, face normals, each family's ratio to no
motion. The unseen split and the release figures are reported, never chosen on.

Run: python benchmarks/rest_driver_v2.py --human runs/rest_driver_small_v2/last.pt, then
     --quadruped runs/quadruped_rest_driver_small/last.pt, then --release human, --release quadruped
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain as domain_named
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.pipeline.checkpoint import load_model, shipped
from lart_mini.pipeline.inference import transfer
from lart_mini.pipeline.via_rest import REST_DRIVER, rest_body
# beside this script
from release_pairs import append, paired, paired_release, paired_tables, setting_rows

CHOICE_SAMPLES = {"small": 128, "smpl": 24}
RELEASE_SAMPLES, SMPL_SAMPLES = 128, 32
OUT = Path(__file__).with_suffix(".md")
CHOICE = Path(__file__).with_suffix(".json")
FULL = {"self_correct": True, "via_rest": True, "rigid": True}
UNREFINED = {"self_correct": True, "via_rest": True}  # the unposing is still refined; the answer is not
#: setting name -> (answering model: "model" or "candidate", transfer's options)
SETTINGS = {
    "human": {"package": ("driver", FULL), "candidate": ("candidate", FULL)},
    "quadruped": {"plain": (None, {}), "rigid": (None, {"rigid": True}),
                  "via rest, own answers": (None, FULL), "via rest, candidate answers": ("candidate", FULL),
                  "via rest, own answers, not refined": (None, UNREFINED),
                  "via rest, candidate answers, not refined": ("candidate", UNREFINED)},
}
BEFORE = {"human": "package", "quadruped": "plain"}
MODEL = {"human": "lart_small", "quadruped": "quadruped_small"}


def models(domain: str, candidate: str, driver: str = REST_DRIVER) -> dict:
    """The domain's shipped model, the candidate and, for the human, the package's rest driver `driver`
    (a shipped name: once the candidate is shipped, the driver it was chosen against is retired as
    rest_driver_small_v1, the choice file's "before_driver")."""
    out = {"model": load_model(shipped(MODEL[domain]))[0], "candidate": load_model(Path(candidate))[0]}
    if domain == "human":
        out["driver"] = load_model(shipped(driver))[0]
    return out


def answerer(domain: str, loaded: dict):
    """answers(tensors, settings) -> {setting: (T, N2, 3)} for `release_pairs.setting_rows`, each
    through the package's `transfer` (which builds its own rigid refiner from the target's faces)."""
    scale, rest = domain_named(domain).scale, rest_body(domain)

    def answers(t, wanted):
        out = {}
        for name in wanted:
            who, how = SETTINGS[domain][name]
            out[name] = transfer(loaded["model"], t["driving"], t["target"], scale=scale, target_faces=t["target_faces"],
                                 rest=rest, rest_driver=loaded[who] if who else None, **how)
        return out
    return answers


def rows(domain: str, loaded: dict, split: str, samples: int, resolution: str, seed: int, wanted) -> list[dict]:
    """`release_pairs.setting_rows` of the wanted settings on a split's first `samples` (seed `seed`)."""
    ds = TripletDataset(TripletConfig(split=split, frames=3, length=samples, seed=seed, domain=domain,
                                      target_resolution=resolution))
    return setting_rows(ds, answerer(domain, loaded), wanted)


def record(domain: str, candidate: str, chosen: str, text: list[str]) -> None:
    choices = json.loads(CHOICE.read_text()) if CHOICE.is_file() else {}
    choices[domain] = {"candidate": candidate, "chosen": chosen}
    CHOICE.write_text(json.dumps(choices, indent=1) + "\n")
    with OUT.open("a") as fh:
        fh.write("\n".join(text) + "\n")
    print("\n".join(text))


def header() -> list[str]:
    if OUT.is_file():
        return []
    return ["# Two more rest drivers: a longer one for the human, a first one for the quadruped", "",
            "`benchmarks/rest_driver_v2.py` (its docstring states both rules). PMD x 1e-4.", ""]


def choose(domain: str, candidate: str) -> None:
    torch.set_num_threads(2)
    start = time.time()
    loaded = models(domain, candidate)
    names = list(SETTINGS[domain])
    resolutions = CHOICE_SAMPLES if domain == "human" else {"small": CHOICE_SAMPLES["small"]}
    got = {res: rows(domain, loaded, "seen", n, res, 1, names) for res, n in resolutions.items()}
    means = {res: {k: float(np.mean([r[k] for r in got[res]])) for k in names} for res in got}
    before = BEFORE[domain]
    score = {k: float(np.mean([means[res][k] / means[res][before] for res in means])) for k in names}
    chosen = ("candidate" if score["candidate"] < 1 else "package") if domain == "human" else min(score, key=score.get)
    cols = " | ".join(f"PMD at {'1,200' if res == 'small' else '6,890'}" for res in means)
    lines = [f"| {k} | " + " | ".join(f"{means[res][k] * 1e4:.3f}" for res in means)
             + f" | {score[k]:.3f}{' (chosen)' if k == chosen else ''} |" for k in names]
    text = header() + [
        f"## {domain}: the choice", "",
        f"`python benchmarks/rest_driver_v2.py --{domain} {candidate}`; torch {torch.__version__}, "
        f"{torch.get_num_threads()} threads, {cpu_model()}, {(time.time() - start) / 60:.1f} min. The {domain}'s "
        "seen split, samples of seed 1 (not the release's): "
        + ", ".join(f"{n} at {'1,200' if res == 'small' else '6,890'} target vertices" for res, n in resolutions.items())
        + f". Relative: PMD over the setting before ({before}), mean over the resolutions.", "",
        f"| setting | {cols} | relative |", "|---" * (len(means) + 2) + "|", *lines, ""]
    record(domain, candidate, chosen, text)


def release(domain: str) -> None:
    torch.set_num_threads(2)
    start = time.time()
    c = json.loads(CHOICE.read_text())[domain]
    before, chosen = BEFORE[domain], c["chosen"]
    loaded = models(domain, c["candidate"], c.get("before_driver", REST_DRIVER))
    runs = [("seen", RELEASE_SAMPLES, "small"), ("unseen", RELEASE_SAMPLES, "small")]
    if domain == "human":
        runs.append(("seen", SMPL_SAMPLES, "smpl"))
    summary, families, _ = paired_release(runs, lambda split, samples, resolution: paired(
        rows(domain, loaded, split, samples, resolution, 0, [before, chosen]), before, chosen))
    append(OUT, [f"## {domain}: release, {chosen} against {before}", "",
                 f"`python benchmarks/rest_driver_v2.py --release {domain}`; {cpu_model()}, "
                 f"{(time.time() - start) / 60:.1f} min. The release evaluation's samples (seed 0). Gain: before - "
                 "choice, its 95% bootstrap interval, samples better.", "", *paired_tables(summary, families)])


if __name__ == "__main__":
    flag, arg = sys.argv[1], sys.argv[2]
    if flag == "--release":
        release(arg)
    else:
        choose(flag.lstrip("-"), arg)
