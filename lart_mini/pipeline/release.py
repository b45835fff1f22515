"""What a released checkpoint is reported with: the splits, the 6,890-vertex body, bodies that are not the template's own.

`release_evaluation` is what `lart-mini release` and `lart-mini evaluate --release` write
(the `.eval.json` beside a checkpoint) and `report` its Markdown tables (the `.eval.md`).
Each split and body is scored as `lart_mini.pipeline.evaluation.evaluate` scores one: PMD
(m^2; tables x 1e-4) with a 95% bootstrap interval over samples, the face-normal error
(degrees) and the edge distortion, each beside the no-motion baseline's.
"""
from __future__ import annotations

import torch

from data_gen.dataset import TripletConfig, TripletDataset, driving_rest, make_triplet
from data_gen.variants import VARIANTS, variant_triplet
from lart_mini.network.model import LART
from .evaluation import answering, check_driving_turns, evaluate, sample_scores, summary, whole_pipeline
from .rigid import RigidRefiner


@torch.no_grad()
def evaluate_bodies(model: LART | None, samples: int = 32, split: str = "seen",
                    variants: tuple[str, ...] = VARIANTS, seed: int = 0, mirror: bool = False,
                    self_correct: bool = False, via_rest: bool = False, rigid: bool = False,
                    rest_driver: LART | None = None, drive_correct: bool = False, twist: bool = False,
                    driving_turns: bool = False) -> dict:
    """PMD and surface quality on target bodies that are not the template's own (human).

    For each variant of `data_gen.variants` (locally subdivided extremities, uniform
    subdivision, another meshing of the body, proportions outside the training range), the
    first `samples` of a split are scored as `evaluate` does, beside the same samples with
    the template's own target ("original"). On a subdivided body PMD is taken on the
    original vertices only, so it compares with "original" sample for sample. `mirror`,
    `self_correct`, `via_rest`, `rigid`, `rest_driver`, `drive_correct`, `twist`, `driving_turns`:
    as `evaluate`.

    Returns:
        {variant: {"samples", "pmd", "pmd_ci95", "no_motion_pmd", ...}} including "original".
    """
    config = TripletConfig(split=split, seed=seed)
    check_driving_turns(driving_turns, via_rest)
    run = whole_pipeline(answering(model, mirror, self_correct, via_rest, rest_driver=rest_driver), rigid,
                         drive_correct, twist)
    out = {}
    for variant in ("original", *variants):
        rows = []
        for i in range(samples):
            trip = make_triplet(config, i) if variant == "original" else variant_triplet(config, i, variant)
            it = TripletDataset.tensors(trip)
            refiners = [RigidRefiner(it["target"], it["target_faces"])] if rigid or via_rest else None
            rests = torch.from_numpy(driving_rest(config, trip)).float()[None] if driving_turns else None
            pred = None if model is None else run(it["driving"][None], it["target"][None], refiners,
                                                  [it["driving_faces"]], [it["target_faces"]], rests)[0]
            rows.append(sample_scores(pred, it["target"], it["ground_truth"], it["target_faces"],
                                      keep=trip.info.get("n_original")))
        out[variant] = {"samples": samples, **summary(rows, model is not None)}
    return out


def release_evaluation(model: LART, domain: str = "human", samples: int = 128, body_samples: int = 32,
                       smpl_samples: int = 32, mirror: bool = False, self_correct: bool = False,
                       via_rest: bool = False, rigid: bool = False, rest_driver: LART | None = None,
                       drive_correct: bool = False, twist: bool = False, driving_turns: bool = False) -> dict:
    """Everything a shipped checkpoint is reported with (`lart-mini release` and `evaluate`).

    The seen and unseen splits (with per-family means) on `samples` each; for the human also
    the seen split onto the 6,890-vertex body ("seen_smpl", `smpl_samples`) and the bodies
    that are not the template's own (`evaluate_bodies`, `body_samples`). `mirror`,
    `self_correct`, `via_rest`, `rigid`: all of it for the model's mirror average
    (`lart_mini.pipeline.mirror`), self-corrected (`lart_mini.pipeline.self_correct`), blended
    via the target at rest (`lart_mini.pipeline.via_rest`), rigidly refined
    (`lart_mini.pipeline.rigid`), or any of them together; `rest_driver`, `drive_correct`, `twist`,
    `driving_turns`: as `evaluate`.
    """
    how = {"mirror": mirror, "self_correct": self_correct, "via_rest": via_rest, "rigid": rigid,
           "rest_driver": rest_driver, "drive_correct": drive_correct, "twist": twist,
           "driving_turns": driving_turns}
    out = {"results": [evaluate(model, split, samples=samples, domain=domain, **how)
                       for split in ("seen", "unseen")]}
    if domain == "human":
        out["seen_smpl"] = evaluate(model, "seen", samples=smpl_samples, target_resolution="smpl", **how)
        # The "decimated" body is the seen split's first samples on the 6,890-vertex target:
        # with as many samples it is seen_smpl again, so it is not computed twice.
        reuse = smpl_samples == body_samples
        variants = tuple(v for v in VARIANTS if not (reuse and v == "decimated"))
        bodies = evaluate_bodies(model, samples=body_samples, variants=variants, **how)
        if reuse:
            bodies["decimated"] = {k: v for k, v in out["seen_smpl"].items() if k not in ("split", "families", "targets")}
        out["bodies"] = {name: bodies[name] for name in ("original", *VARIANTS)}  # the usual order
    return out


def report(evaluation: dict) -> str:
    """Markdown tables of a `release_evaluation` result (PMD x 1e-4, degrees, ratios to no motion)."""
    def line(name, r):
        ci = f" [{r['pmd_ci95'][0] * 1e4:.2f}, {r['pmd_ci95'][1] * 1e4:.2f}]" if "pmd_ci95" in r else ""
        return (f"| {name} | {r['samples']} | {r['pmd'] * 1e4:.2f}{ci} "
                f"| {r['no_motion_pmd'] * 1e4:.2f} | {r['pmd'] / r['no_motion_pmd']:.3f} "
                f"| {r['normal_error_deg']:.1f} ({r['no_motion_normal_error_deg']:.1f}) "
                f"| {r['edge_distortion']:.3f} ({r['no_motion_edge_distortion']:.3f}) |")

    head = ("| {} | samples | PMD x 1e-4 [95% CI] | no motion | ratio | normal error, deg (no motion) "
            "| edge distortion (no motion) |\n|---|---|---|---|---|---|---|")
    rows = [head.format("split")]
    for r in evaluation["results"]:
        rows.append(line(r["split"], r))
        rows += [line(f"{r['split']}: {f}", v) for f, v in r.get("families", {}).items()]
        rows += [line(f"{r['split']}: {f}", v) for f, v in r.get("targets", {}).items()]
    if "seen_smpl" in evaluation:
        rows.append(line("seen, 6,890-vertex target", evaluation["seen_smpl"]))
    if "bodies" in evaluation:
        rows += ["", head.format("target body (seen split)")]
        rows += [line(name, r) for name, r in evaluation["bodies"].items()]
    return "\n".join(rows)
