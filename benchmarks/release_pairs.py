"""The human's target bodies scored with an inference option, beside the checkpoint's plain release figures.

Shared by `mirror_average.py`, `self_correct.py`, `rigid.py`, `via_rest.py`, `via_rest_rounds.py`
and `rest_driver.py` (run as scripts, each finds this file beside it): the 6,890-vertex target
and every body variant, 32 seen samples each, the same samples as the checkpoint's eval.json,
which holds the plain model's figures; two settings scored sample by sample and their paired
gain; each family's ratio to no motion; and what an option costs in `transfer`, timed in turns.
"""
from __future__ import annotations

import json
import time

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset, make_triplet

from lart_mini.meshes.surface import normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import shipped
from lart_mini.pipeline.evaluation import bootstrap_ci, evaluate
from lart_mini.pipeline.release import evaluate_bodies
from lart_mini.pipeline.inference import transfer
from lart_mini.pipeline.rigid import RigidRefiner

SAMPLES = 32


def body_pairs(model, name: str, smpl: bool = True, **how) -> list[tuple[str, dict, dict]]:
    """(label, plain figures from eval.json, figures with `how`) for each target body.

    Args:
        model: the checkpoint `name`, loaded. smpl: include the 6,890-vertex target.
        how: `evaluate`'s mirror= / self_correct= / via_rest= / rigid=.
    """
    stored = json.loads(shipped(name).with_suffix(".eval.json").read_text())
    pairs = [("seen, 6,890-vertex target", stored["seen_smpl"],
              evaluate(model, "seen", samples=SAMPLES, target_resolution="smpl", **how))] if smpl else []
    pairs += [(variant, stored["bodies"][variant], r)
              for variant, r in evaluate_bodies(model, samples=SAMPLES, **how).items()]
    return pairs


@torch.no_grad()
def setting_rows(ds: TripletDataset, answers, settings) -> list[dict]:
    """Per sample of `ds`: family, target kind ("at_rest"), no-motion PMD ("still"), and for each
    of `settings` its PMD (keyed by the setting) and face-normal error (f"normals {setting}", degrees).

    `answers(tensors, settings)` gives {setting: the answer (T, N2, 3)}, `tensors` being the
    sample's `TripletDataset.tensors` (driving (T, N1, 3), target (N2, 3), target_faces, ...) and
    the triplet itself under "triplet".
    """
    rows = []
    for i in range(len(ds)):
        trip = ds.triplet(i)
        t = {**TripletDataset.tensors(trip), "triplet": trip}
        tg, gt, faces = t["target"], t["ground_truth"], t["target_faces"]
        got = answers(t, settings)
        rows.append({"family": trip.info["family"], "at_rest": trip.info["target_at_rest"],
                     "still": float(pmd(tg.expand_as(gt), gt)),
                     **{s: float(pmd(got[s], gt)) for s in settings},
                     **{f"normals {s}": float(normal_error_deg(got[s], gt, faces).mean()) for s in settings}})
    return rows


def paired(rows: list[dict], before, chosen) -> list[dict]:
    """`setting_rows` of two settings with their figures also under "before", "chosen",
    "normals_before" and "normals_chosen" (what `gain`, `summary_row` and `family_rows` read)."""
    return [{**r, "before": r[before], "chosen": r[chosen], "normals_before": r[f"normals {before}"],
             "normals_chosen": r[f"normals {chosen}"]} for r in rows]


def paired_rows(ds: TripletDataset, rest: torch.Tensor, answers, before, chosen) -> list[dict]:
    """`paired` `setting_rows` of two settings whose answers are refined via rest.

    `answers(driving (1, T, N1, 3), target (1, N2, 3), refine, rest, settings)` gives
    {setting: the refined answer (T, N2, 3)} (`via_rest_rounds.py`, `rest_driver.py`); `refine`
    is a RigidRefiner of the sample's target.
    """
    def run(t, settings):
        tg = t["target"][None]
        return answers(t["driving"][None], tg, RigidRefiner(tg[0], t["target_faces"]), rest, settings)
    return paired(setting_rows(ds, run, [before, chosen]), before, chosen)


def gain(rows: list[dict]) -> str:
    """`+g [lo, hi], k of n`: the mean paired gain before - chosen (x 1e-4), its 95% bootstrap
    interval, and how many samples the choice is better on."""
    g = (np.array([r["before"] for r in rows]) - np.array([r["chosen"] for r in rows])) * 1e4
    lo, hi = bootstrap_ci(g)
    return f"{g.mean():+.2f} [{lo:+.2f}, {hi:+.2f}], {(g > 0).sum()} of {len(g)}"


def summary_row(label: str, rows: list[dict]) -> str:
    """Table row `| label | samples | before | chosen | gain | posed | at rest | normals |` of `paired_rows`
    (PMD x 1e-4; posed targets and targets at rest before -> chosen; face normals, degrees)."""
    return (f"| {label} | {len(rows)} | {mean(rows, 'before') * 1e4:.2f} | {mean(rows, 'chosen') * 1e4:.2f} "
            f"| {gain(rows)} {target_kind_cells(rows, 'before', 'chosen')}"
            f"| {mean(rows, 'normals_before'):.1f} -> {mean(rows, 'normals_chosen'):.1f} |")


def mean(rows: list[dict], key) -> float:
    """The mean of one key of per-sample rows."""
    return float(np.mean([r[key] for r in rows]))


def target_kind_cells(rows: list[dict], before, after) -> str:
    """Table cells `| posed: before -> after | at rest: before -> after `, PMD x 1e-4, from rows'
    "at_rest" flags (the targets posed and at rest, each a mean over its samples)."""
    posed = [r for r in rows if not r["at_rest"]]
    rest = [r for r in rows if r["at_rest"]]
    return "".join(f"| {mean(kind, before) * 1e4:.2f} -> {mean(kind, after) * 1e4:.2f} " for kind in (posed, rest))


def family_rows(label: str, rows: list[dict], keys: tuple[str, ...]) -> list[str]:
    """Table rows `| label: family | samples | ratio | ... |`, one per motion family, sorted.

    Each ratio is the family's mean of a key of `rows` (PMD, m^2) over its mean no-motion PMD
    (`rows[i]["still"]`), for each of `keys` in turn.
    """
    lines = []
    for family in sorted({r["family"] for r in rows}):
        sel = [r for r in rows if r["family"] == family]
        still = np.mean([r["still"] for r in sel])
        lines.append(f"| {label}: {family} | {len(sel)} | "
                     + " | ".join(f"{np.mean([r[k] for r in sel]) / still:.3f}" for k in keys) + " |")
    return lines


def paired_release(runs, rows_of) -> tuple[list[str], list[str], dict[str, list[dict]]]:
    """A paired release comparison, run by run: (summary rows, family rows, {label: rows}).

    `runs`: (split, samples, resolution) triples; `rows_of(split, samples, resolution)` gives that
    run's `paired` rows. Each run is a `summary_row` labelled by its split (", 6,890-vertex
    target" added for resolution "smpl", which adds no family rows), printed as it ends.
    """
    summary, families, got = [], [], {}
    for split, samples, resolution in runs:
        rows = rows_of(split, samples, resolution)
        label = split + (", 6,890-vertex target" if resolution == "smpl" else "")
        got[label] = rows
        summary.append(summary_row(label, rows))
        if resolution == "small":
            families += family_rows(split, rows, ("before", "chosen"))
        print(summary[-1], flush=True)
    return summary, families, got


def paired_tables(summary: list[str], families: list[str]) -> list[str]:
    """The two release tables of a paired comparison: `summary_row`s under their header, then
    `family_rows` (before, chosen) under theirs; markdown lines ending with a blank one."""
    return ["| split | samples | before | choice | gain | posed | at rest | normals (deg) |",
            "|---|---|---|---|---|---|---|---|", *summary, "",
            "| family | samples | before / no motion | choice / no motion |", "|---|---|---|---|", *families, ""]


def body_table(got: dict) -> list[str]:
    """The table `| body | samples | PMD [95% CI] | of no motion | normals |` of `evaluate_bodies`'
    answer (PMD x 1e-4, normals in degrees), then the locally subdivided / original ratio where both
    are in it; markdown lines ending with a blank one."""
    lines = ["| body | samples | PMD x 1e-4 [95% CI] | of no motion | normals (deg) |", "|---|---|---|---|---|"]
    lines += [f"| {name} | {r['samples']} | {r['pmd'] * 1e4:.2f} [{r['pmd_ci95'][0] * 1e4:.2f}, {r['pmd_ci95'][1] * 1e4:.2f}] "
             f"| {r['pmd'] / r['no_motion_pmd']:.3f} | {r['normal_error_deg']:.1f} |" for name, r in got.items()]
    if "subdivided_extremities" in got and "original" in got:
        lines += ["", f"Locally subdivided / original: {got['subdivided_extremities']['pmd'] / got['original']['pmd']:.3f}."]
    return lines + [""]


def write_choice(path, text: list[str], chosen, means: dict) -> None:
    """Write a choice's figures file (markdown lines) and, beside it as .json, the choice and the
    means it was made on (what the study's `--release` reads back); print the lines."""
    path.write_text("\n".join(text))
    path.with_suffix(".json").write_text(json.dumps({"chosen": chosen, "means": means}, indent=1) + "\n")
    print("\n".join(text))


def chosen_in(path):
    """The choice `write_choice` recorded beside `path`."""
    return json.loads(path.with_suffix(".json").read_text())["chosen"]


def append(path, text: list[str]) -> None:
    """Append markdown lines to a benchmark's figures file, and print them."""
    with open(path, "a") as fh:
        fh.write("\n".join(text) + "\n")
    print("\n".join(text))


@torch.no_grad()
def turn_times(model, settings, frames: int = 30, rounds: int = 3, index: int = 0):
    """ms per output frame of `transfer` for several settings, timed in turns.

    `frames` SMPL-sized driving frames onto the 6,890- and the 28,000-vertex target (the seen
    split's sample `index`); `settings(sample)` gives {name: `transfer`'s keywords} for that
    triplet. Each setting is warmed up on 3 frames, then all are run in turns, `rounds` times.

    Returns:
        [(N2, {name: median ms per frame})], one per target.
    """
    out = []
    for resolution in ("smpl", "detailed"):
        s = make_triplet(TripletConfig(split="seen", frames=frames, driving_resolution="smpl",
                                       target_resolution=resolution), index)
        d, t = torch.tensor(s.driving, dtype=torch.float32), torch.tensor(s.target, dtype=torch.float32)
        how = settings(s)
        for kw in how.values():
            transfer(model, d[:3], t, **kw)  # warm-up
        times = {k: [] for k in how}
        for _ in range(rounds):
            for k, kw in how.items():
                start = time.perf_counter()
                transfer(model, d, t, **kw)
                times[k].append((time.perf_counter() - start) * 1000 / frames)
        out.append((t.shape[0], {k: float(np.median(v)) for k, v in times.items()}))
    return out


def cost_rows(model, frames: int = 30, rounds: int = 3, index: int = 0, **option) -> list[str]:
    """Table rows `| N2 | plain | with option | ratio |`, ms per output frame of `transfer`
    (`turn_times`), plain and with `option` (`transfer`'s keywords, e.g. self_correct=True; the
    target's faces are passed too)."""
    got = turn_times(model, lambda s: {"plain": {"target_faces": s.target_faces},
                                       "option": {"target_faces": s.target_faces, **option}}, frames, rounds, index)
    return [f"| {n:,} | {ms['plain']:.1f} | {ms['option']:.1f} | x{ms['option'] / ms['plain']:.2f} |" for n, ms in got]
