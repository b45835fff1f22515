"""Target bodies that are not the training template's own, for evaluation, with exact ground truth.

`variant_triplet(config, index, variant)` changes only the target (and its ground truth) of
`make_triplet(config, index)`; the driving sequence, motion and shapes are the same sample's.

    subdivided_extremities: hands, head and feet (the body's `extremity_mask`) subdivided
        twice, closed by green splits; the rest of the mesh untouched (the human only).
    uniform_subdivision: every face split 1-to-4 once (4F faces).
    decimated: the same body meshed at another resolution of the domain: the next coarser
        one if there is one, else the next finer (for "small": "smpl", 6,890 vertices,
        since no coarser human exists). Exact ground truth by `make_triplet` itself.
    out_of_range: the target shape with every parameter at 3 to 3.5 sd from its mean,
        random sign, outside the +-2.5 sd truncation of training (the body's
        `out_of_range_shape`: the human only; its belly is clipped to >= 0 as in sampling).

For the subdivided variants the original (shuffled) vertices come first, then the new ones
(shuffled among themselves when `config.shuffle`); `info["n_original"]` says how many, and
error is to be taken on those. `target_perm` keeps its meaning for them: (n_original,).

Dimensions: T frames, N2 target vertices, N' = N2 + new vertices.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .dataset import MAX_START, SPLITS, Triplet, TripletConfig, centre, make_triplet
from .domains import domain
from .motions import frame_times
from .remesh import densify_target

VARIANTS = ("subdivided_extremities", "uniform_subdivision", "decimated", "out_of_range")
#: |z| range of the out-of-range shapes, in standard deviations (training: |z| <= 2.5).
OUT_OF_RANGE_Z = (3.0, 3.5)
_VARIANT_STREAM = 11  # seed-sequence tag of the variants' own draws (never make_triplet's)


def _rng(config: TripletConfig, index: int) -> np.random.Generator:
    return np.random.default_rng([config.seed, SPLITS[config.split][0], index, _VARIANT_STREAM])


def _subdivided(config: TripletConfig, index: int, variant: str) -> Triplet:
    base = make_triplet(config, index)
    if variant == "uniform_subdivision":
        masks = [np.ones(len(base.target_faces), dtype=bool)]
    else:
        dom = domain(config.domain)
        if dom.extremity_mask is None:
            raise ValueError(f"{variant!r} needs a body with an extremity_mask (the human), got domain {dom.name!r}")
        # The mask is made on the shaped rest body in template order: face order is the
        # template's in the triplet too, so it applies whether the target is at rest or posed.
        tmpl = dom.template(config.target_resolution)
        rest, skeleton = dom.shaped_rest(tmpl, dom.shape(**base.info["target_shape"]))
        mask = dom.extremity_mask(rest, tmpl.faces, skeleton)
        masks = [mask, mask]
    target, gt, faces, n = densify_target(base.target, base.ground_truth, base.target_faces, masks)
    if config.shuffle:  # the new vertices' order (sorted edges) would tell their parents apart
        order = np.concatenate([np.arange(n), n + _rng(config, index).permutation(len(target) - n)])
        target, gt, faces = target[order], gt[:, order], np.argsort(order)[faces]
    info = {**base.info, "variant": variant, "n_original": n}
    return Triplet(base.driving, target, gt, base.driving_faces, faces, base.driving_perm, base.target_perm, info)


def _decimated(config: TripletConfig, index: int) -> Triplet:
    resolutions = domain(config.domain).resolutions
    if len(resolutions) < 2:
        raise ValueError(f"'decimated' needs a second resolution; the {config.domain} has {resolutions}")
    i = resolutions.index(config.target_resolution)
    other = resolutions[i - 1] if i > 0 else resolutions[1]  # resolutions are listed coarse to fine
    trip = make_triplet(replace(config, target_resolution=other), index)
    trip.info.update(variant="decimated", target_resolution=other, n_original=len(trip.target))
    return trip


def _out_of_range(config: TripletConfig, index: int) -> Triplet:
    dom = domain(config.domain)
    if dom.out_of_range_shape is None:
        raise ValueError(f"'out_of_range' needs a body with an out_of_range_shape (the human), got domain {dom.name!r}")
    base = make_triplet(config, index)
    rng = _rng(config, index)
    shape = dom.out_of_range_shape(rng, OUT_OF_RANGE_Z)
    tmpl = dom.template(config.target_resolution)
    # The same motion and window as the sample (rebuilt from its info), on the new shape.
    motion = dom.motion(base.info["family"], dict(base.info["params"]))
    times = frame_times(config.frames, base.info["start"], config.frame_step)
    perm = base.target_perm  # same template, so the sample's shuffle and faces apply as is
    gt = centre(dom.pose(tmpl, shape, motion, times))[:, perm]
    if base.info["target_at_rest"]:
        target = centre(dom.shaped_rest(tmpl, shape)[0])
    else:  # make_triplet does not record the target's pose: draw one the same way
        target = centre(dom.pose(tmpl, shape, dom.sample_motion(rng, dom.seen), [rng.uniform(0.0, MAX_START)])[0])
    info = {**base.info, "variant": "out_of_range", "target_shape": shape.to_dict(), "n_original": len(perm)}
    return Triplet(base.driving, target[perm], gt, base.driving_faces, base.target_faces, base.driving_perm, perm,
                   info)


def variant_triplet(config: TripletConfig, index: int, variant: str) -> Triplet:
    """The sample `index` of `config` with its target body replaced by `variant` (see VARIANTS)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    if variant == "decimated":
        return _decimated(config, index)
    if variant == "out_of_range":
        return _out_of_range(config, index)
    return _subdivided(config, index, variant)
