"""Evaluation with NPT's protocol: PMD on the seen and unseen splits, beside the no-motion baseline.

PMD is the squared vertex error after centring prediction and ground truth on their
bounding-box centres, averaged over frames, vertices and xyz (an MSE, m^2; tables show it
x 1e-4). The no-motion baseline answers every frame with the target left as it is.
Beside PMD: the face-normal error (degrees) and the edge distortion (dimensionless) of
lart_mini.meshes.surface, and a bootstrap interval of the mean PMD over samples.
What a released checkpoint is reported with (the splits, the 6,890-vertex body, the bodies
that are not the template's own, their tables) is `lart_mini.pipeline.release`.
"""
from __future__ import annotations

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset, driving_rest

from lart_mini.meshes.surface import edge_distortion, normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.network.model import LART
from .drive_correct import drive_corrected
from .driving_turns import remade
from .inference import transfer
from .mirror import MirrorAveraged, check_symmetric
from .rigid import RigidRefiner
from .self_correct import SelfCorrected
from .twist import TwistGain
from .via_rest import UNPOSE_ALPHA, answer_setting, rest_body, via_rest as blend_via_rest


def bootstrap_ci(values, resamples: int = 1000, level: float = 0.95, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of `values`.

    Resamples the S values with replacement `resamples` times and takes the
    (1 - level) / 2 and (1 + level) / 2 quantiles of the resampled means. A fixed seed
    makes the interval reproducible.

    Args:
        values: array-like of shape (S,), S >= 1, in any unit.
        resamples: number of bootstrap resamples.
        level: coverage in (0, 1).
        seed: seed of the numpy Generator.

    Returns:
        (lo, hi), floats in the unit of `values`.
    """
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"values must have shape (S,) with S >= 1, got {x.shape}")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    if resamples < 1:
        raise ValueError(f"resamples must be at least 1, got {resamples}")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)  # (resamples,)
    lo, hi = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


@torch.no_grad()
def evaluate(model: LART | None, split: str, samples: int = 128, frames: int = 3,
             resolution: str = "small", target_resolution: str | None = None,
             batch_size: int = 8, noise: float = 0.0, seed: int = 0,
             window: int | None = None, domain: str = "human", mirror: bool = False,
             self_correct: bool = False, via_rest: bool = False, rigid: bool = False,
             rest_driver: LART | None = None, drive_correct: bool = False, twist: bool = False,
             driving_turns: bool = False) -> dict:
    """PMD (m^2) and surface quality of `model` and of the no-motion baseline on a split.

    Args:
        model: a LART (any variant), or None to score the no-motion baseline only.
        split: "seen" or "unseen" ("train" works too, for a training-set check).
        samples: score the first `samples` of the split.
        frames: T of each window.
        domain: the body domain of the samples (data_gen.domains).
        window: feed the model `window` frames at a time without overlap (1 for a
            single-frame model); None feeds each T-frame sample whole.
        mirror: score the mirror average of the model (`lart_mini.pipeline.mirror`).
        self_correct: score the model with its self-transfer error partly taken off
            (`lart_mini.pipeline.self_correct`; after the mirror average, with both).
        via_rest: score the answer blended with the transfer onto the target brought to rest
            by the model (`lart_mini.pipeline.via_rest`, with the domain's template at rest).
        rest_driver: for `via_rest`, the model that answers onto the target and its estimate
            at rest (as `transfer`'s).
        rigid: score the answer refined as rigidly as possible towards the target's own
            surface (`lart_mini.pipeline.rigid`; after the others).
        drive_correct: feed the model the driving sequence corrected by its error on the driving
            body (`lart_mini.pipeline.drive_correct`, with every option above), as `transfer` does.
        twist: score the answer with every elongated piece turned further about its own axis
            (`lart_mini.pipeline.twist`; last of all), as `transfer` does.
        driving_turns: score the answer re-made by the driving body's turns from its rest mesh
            (data_gen's, `data_gen.dataset.driving_rest`; `lart_mini.pipeline.driving_turns`),
            as `transfer(driving_rest=...)` does, before `twist`. Needs `via_rest` (half the
            targets are posed: each is turned from its estimate at rest).

    Returns:
        {"split", "samples", "no_motion_pmd" (m^2), "no_motion_normal_error_deg" (degrees),
        "no_motion_edge_distortion"} and, with a model, "pmd" (m^2), "pmd_ci95" ([lo, hi]
        in m^2, a 95% bootstrap interval of the mean over samples), "normal_error_deg"
        and "edge_distortion". Surface metrics are means over frames, then samples.
        "families" holds the same per motion family, each with its own interval (wide where
        a family has few samples: the split's families share its `samples`); "targets" the
        same for targets at rest and targets in a pose of their own (half each; a posed
        target is harder: the model must undo the target's pose as well as apply the driving one).
    """
    config = TripletConfig(split=split, frames=frames, driving_resolution=resolution,
                           target_resolution=target_resolution or resolution, length=samples, noise=noise, seed=seed,
                           domain=domain)
    ds = TripletDataset(config)
    check_driving_turns(driving_turns, via_rest)
    device = next(model.parameters()).device if model is not None else torch.device("cpu")
    if model is not None:
        model.eval()
        if mirror:
            check_symmetric(domain)
    run = whole_pipeline(answering(model, mirror, self_correct, via_rest, domain, rest_driver), rigid, drive_correct,
                         twist)
    rows = []  # one dict of per-sample scores per sample
    for start in range(0, samples, batch_size):
        trips = [ds.triplet(i) for i in range(start, min(start + batch_size, samples))]
        items = [TripletDataset.tensors(t) for t in trips]
        driving = torch.stack([it["driving"] for it in items]).to(device)
        target = torch.stack([it["target"] for it in items]).to(device)
        gt = torch.stack([it["ground_truth"] for it in items]).to(device)
        rests = torch.stack([torch.from_numpy(driving_rest(config, t)).float() for t in trips]).to(device) \
            if driving_turns else None  # (B, N1, 3)
        pred = None
        if model is not None:
            if window is None:
                # faces differ per sample (re-indexed to each sample's shuffled vertex order)
                refiners = [RigidRefiner(tg, it["target_faces"]) for tg, it in zip(target, items)] if rigid or via_rest else None
                pred = run(driving, target, refiners, [it["driving_faces"] for it in items],
                           [it["target_faces"] for it in items], rests)
            else:  # one sample at a time: transfer takes one set of faces, and builds its refiner once
                pred = torch.stack([transfer(model, d, tg, window=window, overlap=0, mirror=mirror,
                                             self_correct=self_correct, via_rest=via_rest, rigid=rigid,
                                             target_faces=it["target_faces"], rest=rest_body(domain),
                                             rest_driver=rest_driver, drive_correct=drive_correct,
                                             driving_faces=it["driving_faces"], twist=twist,
                                             driving_rest=None if rests is None else rests[b])
                                    for b, (d, tg, it) in enumerate(zip(driving, target, items))])
        for b, (trip, it) in enumerate(zip(trips, items)):
            rows.append({"family": trip.info["family"],
                         "target": "target at rest" if trip.info["target_at_rest"] else "target posed",
                         **sample_scores(None if pred is None else pred[b], target[b], gt[b], it["target_faces"].to(device))})
    out = {"split": split, "samples": samples, **summary(rows, model is not None)}
    out["families"] = _groups(rows, "family", model is not None)
    out["targets"] = _groups(rows, "target", model is not None)
    return out


def check_driving_turns(driving_turns: bool, via_rest: bool) -> None:
    """Raise ValueError for `driving_turns` without `via_rest` (`evaluate`, `evaluate_bodies`): the
    samples' posed targets must be turned from their estimates at rest."""
    if driving_turns and not via_rest:
        raise ValueError("driving_turns needs via_rest=True: a posed target is turned from its estimate at rest")


def answering(model: LART | None, mirror: bool, self_correct: bool, via_rest: bool = False, domain: str = "human",
               rest_driver: LART | None = None):
    """What `evaluate` scores, (driving, target, refiners) -> answer: the model, its mirror average,
    either self-corrected, any of them blended via the target at rest (`refiners`: each target's
    RigidRefiner, for `via_rest`; the answers `rest_driver`'s when one is given, as `transfer`
    does); None without a model. Via rest, a dict passed as `keep` is given the targets' estimates
    at rest (`via_rest.via_rest`)."""
    if model is None:
        return None
    if rest_driver is not None and not via_rest:
        raise ValueError("rest_driver answers onto the target brought to rest: pass via_rest=True with it")
    plain = MirrorAveraged(model) if mirror else model
    if rest_driver is not None:
        rest_driver.eval()
    answerer = plain if rest_driver is None else MirrorAveraged(rest_driver) if mirror else rest_driver
    alpha, top = answer_setting(self_correct, via_rest, rest_driver is not None)
    final = SelfCorrected(answerer, alpha=alpha)  # alpha 0: the answerer itself
    if not via_rest:
        return lambda driving, target, refiners=None, keep=None: final(driving, target)
    rest, unposer = rest_body(domain), SelfCorrected(plain, alpha=UNPOSE_ALPHA)
    return lambda driving, target, refiners, keep=None: blend_via_rest(final, driving, target, refiners, rest,
                                                                       unpose=unposer, top=top, keep=keep)


def whole_pipeline(run, rigid: bool, drive_correct: bool, twist: bool = False):
    """`answering`'s run, rigidly refined with `rigid`, fed the corrected driving sequence with
    `drive_correct`, re-made by the driving body's turns where its rests are given and turned last
    with `twist` (as `transfer`: not on the driving body's own transfer): (driving, target,
    refiners, driving faces, target faces (one (F, 3) per sample each), driving rests ((B, N1, 3)
    or None)) -> answer."""
    if run is None:
        return None

    def refined(driving, target, refiners, keep=None):
        pred = run(driving, target, refiners, keep)
        return torch.stack([refine(p) for refine, p in zip(refiners, pred)]) if rigid else pred

    def whole(driving, target, refiners, driving_faces, target_faces, driving_rests=None):
        given = driving  # the driving body's turns are the frames' own, not the corrected ones'
        if drive_correct:  # the driving bodies are targets too, refined the same way
            driving = drive_corrected(refined, driving, None if refiners is None else driving_faces)
        kept: dict = {}
        pred = refined(driving, target, refiners, kept)
        if driving_rests is not None:
            pred = torch.stack([remade(p, d, t, r, f, kept, b, None if refiners is None else refiners[b])
                                for b, (p, d, t, r, f)
                                in enumerate(zip(pred, given, target, driving_rests, target_faces))])
        return torch.stack([TwistGain(t, f)(p) for t, f, p in zip(target, target_faces, pred)]) if twist else pred
    return whole


def _groups(rows: list[dict], key: str, with_model: bool) -> dict:
    """{value of rows' `key`: {"samples", **summary of those rows}}, values sorted."""
    return {v: {"samples": sum(r[key] == v for r in rows), **summary([r for r in rows if r[key] == v], with_model)}
            for v in sorted({r[key] for r in rows})}


def sample_scores(pred, target, gt, faces, keep=None) -> dict:
    """Per-sample PMD (m^2), normal error (deg), edge distortion of `pred` and of no motion.

    Args:
        pred: (T, N, 3) or None. target: (N, 3). gt: (T, N, 3). faces: (F, 3) over all N.
        keep: score only the first `keep` vertices' PMD (a densified body's original vertices).
    """
    still = target[None].expand_as(gt)  # (T, N, 3): the no-motion answer
    cut = slice(None, keep)
    out = {"no_motion_pmd": float(pmd(still[:, cut], gt[:, cut])),
           "no_motion_normal_error_deg": float(normal_error_deg(still, gt, faces).mean()),
           "no_motion_edge_distortion": float(edge_distortion(still, gt, faces).mean())}
    if pred is not None:
        out.update({"pmd": float(pmd(pred[:, cut], gt[:, cut])),
                    "normal_error_deg": float(normal_error_deg(pred, gt, faces).mean()),
                    "edge_distortion": float(edge_distortion(pred, gt, faces).mean())})
    return out


def summary(rows: list[dict], with_model: bool) -> dict:
    """Means over samples of `sample_scores` rows, and a 95% bootstrap interval of the mean PMD."""
    keys = ["no_motion_pmd", "no_motion_normal_error_deg", "no_motion_edge_distortion"]
    if with_model:
        keys += ["pmd", "normal_error_deg", "edge_distortion"]
    out = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    if with_model:
        out["pmd_ci95"] = list(bootstrap_ci([r["pmd"] for r in rows], resamples=1000, level=0.95, seed=0))
    return out
