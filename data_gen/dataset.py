"""Supervised triplets for motion transfer (NPT's protocol on procedural bodies).

A sample: driving = shape A doing motion m over T frames; target = shape B at rest or in
a random pose; ground truth = shape B doing m. The joint angles are shared, so the ground
truth is exact. Every mesh (each frame) is centred on its bounding-box centre.

Splits (fixed, `SPLITS`), for every body domain (`data_gen.domains`):
    train:  the domain's seen families, shapes from a pool of TRAIN_IDENTITIES training identities.
    seen:   the seen families with held-out parameter seeds, held-out shapes.
    unseen: the unseen families (never trained on), held-out shapes.

Every sample is a pure function of (seed, split, index): the same seed gives the same data
in any order, on any worker.

Dimensions: T frames, N1 driving vertices, N2 target vertices, F faces.
"""
from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from .atomic import atomic_open
from .domains import domain
from .explore import EXPLORE
from .motions import frame_times

#: Split name -> (code in the seed sequence, which of the domain's families: "seen" or
#: "unseen" (`Domain.seen` / `Domain.unseen`), default length).
SPLITS = {
    "train": (0, "seen", 100_000),
    "seen": (1, "seen", 128),
    "unseen": (2, "unseen", 128),
}
TRAIN_IDENTITIES = 200
_SHAPE_POOL_STREAM = 7  # seed-sequence tag of the training identity pool
_STILL_STREAM = 11  # seed-sequence tag of the draw that stands the driving body at rest
_MILD_STREAM = 13  # seed-sequence tag of the draws that scale exploring motions towards rest
_SYNC_STREAM = 17  # seed-sequence tag of the draws that synchronise exploring motions' chains
#: Window start times are drawn from [0, MAX_START) seconds of each motion.
MAX_START = 4.0


@dataclass(frozen=True)
class TripletConfig:
    """What a triplet dataset draws.

    Attributes:
        split: "train", "seen" or "unseen".
        frames: T, frames per window.
        frame_step: frames skipped between window frames (1 = contiguous, 30 fps).
        driving_resolution, target_resolution: template resolutions (N1 != N2 allowed).
        shuffle: permute vertices (driving independently; target and ground truth share one).
        noise: standard deviation of Gaussian noise on the driving vertices, metres.
        target_rest_prob: probability that the target is at rest (else a random pose).
        length: number of samples; None for the split's default.
        seed: base seed.
        domain: "human", "quadruped" or "hand" (`data_gen.domains`).
        explore_prob: train split only: the fraction of samples whose motion (and target
            pose) is an exploring motion that sweeps every DOF's range (`data_gen.explore`)
            instead of a seen family. 0 keeps the samples exactly as before it existed.
        explore_mild: the fraction of exploring motions (driving and target pose, each)
            scaled towards rest by a factor uniform in [0, 1].
        explore_sync: the fraction of exploring motions (driving and target pose, each)
            whose chains move as one (`data_gen.explore`, `sync`). 0 keeps the samples
            exactly as before it existed.
        driving_rest_prob: the fraction of samples whose driving body stands at rest in every
            frame, so the ground truth is the target at rest: the task of bringing a posed
            target to rest (`lart_mini.pipeline.via_rest`). 0 keeps the samples exactly as
            before it existed.
    """

    split: str = "train"
    frames: int = 3
    frame_step: int = 1
    driving_resolution: str = "small"
    target_resolution: str = "small"
    shuffle: bool = True
    noise: float = 0.0
    target_rest_prob: float = 0.5
    length: int | None = None
    seed: int = 0
    domain: str = "human"
    explore_prob: float = 0.0
    explore_mild: float = 0.0
    explore_sync: float = 0.0
    driving_rest_prob: float = 0.0

    def __post_init__(self):
        dom = domain(self.domain)  # raises for an unknown domain
        for res in (self.driving_resolution, self.target_resolution):
            if res not in dom.resolutions:
                raise ValueError(f"resolution must be one of {dom.resolutions} for the {dom.name}, got {res!r}")
        if self.split not in SPLITS:
            raise ValueError(f"split must be one of {sorted(SPLITS)}, got {self.split!r}")
        if self.frames < 1 or self.frame_step < 1:
            raise ValueError(f"frames and frame_step must be >= 1, got {self.frames}, {self.frame_step}")
        if self.noise < 0:
            raise ValueError(f"noise must be >= 0 metres, got {self.noise}")
        if not 0.0 <= self.explore_prob <= 1.0:
            raise ValueError(f"explore_prob must be within [0, 1], got {self.explore_prob}")
        if not 0.0 <= self.explore_mild <= 1.0:
            raise ValueError(f"explore_mild must be within [0, 1], got {self.explore_mild}")
        if not 0.0 <= self.explore_sync <= 1.0:
            raise ValueError(f"explore_sync must be within [0, 1], got {self.explore_sync}")
        if not 0.0 <= self.driving_rest_prob <= 1.0:
            raise ValueError(f"driving_rest_prob must be within [0, 1], got {self.driving_rest_prob}")
        if self.explore_prob > 0 and self.split != "train":
            # the test splits measure the named families; exploring motions are for training only
            raise ValueError(f"explore_prob applies to the train split only, got split={self.split!r}")

    @property
    def num_samples(self) -> int:
        return SPLITS[self.split][2] if self.length is None else self.length


@dataclass
class Triplet:
    """One sample, numpy arrays, metres.

    Attributes:
        driving: (T, N1, 3). target: (N2, 3). ground_truth: (T, N2, 3).
        driving_faces: (F1, 3) and target_faces: (F2, 3), re-indexed to the shuffled order.
        driving_perm: (N1,) and target_perm: (N2,): shuffled[k] = unshuffled[perm[k]].
        info: family, motion parameters, shapes, start time.
    """

    driving: np.ndarray
    target: np.ndarray
    ground_truth: np.ndarray
    driving_faces: np.ndarray
    target_faces: np.ndarray
    driving_perm: np.ndarray
    target_perm: np.ndarray
    info: dict


def bbox_centre(vertices: np.ndarray) -> np.ndarray:
    """Bounding-box centres (..., 1, 3) of meshes (..., N, 3)."""
    return (vertices.max(axis=-2, keepdims=True) + vertices.min(axis=-2, keepdims=True)) / 2


def centre(vertices: np.ndarray) -> np.ndarray:
    """Centre each mesh (..., N, 3) on its bounding-box centre (NPT's protocol)."""
    return vertices - bbox_centre(vertices)


def _train_pool(seed: int, dom):
    rng = np.random.default_rng([seed, _SHAPE_POOL_STREAM])
    return [dom.sample_shape(rng) for _ in range(TRAIN_IDENTITIES)]


_POOLS: dict = {}


def _shapes(rng, split: str, seed: int, dom):
    if split != "train":
        return dom.sample_shape(rng), dom.sample_shape(rng)  # held out: fresh from their own stream
    if (dom.name, seed) not in _POOLS:
        _POOLS[(dom.name, seed)] = _train_pool(seed, dom)
    a, b = rng.choice(TRAIN_IDENTITIES, size=2, replace=False)
    return _POOLS[(dom.name, seed)][a], _POOLS[(dom.name, seed)][b]


def _permute(vertices, faces, perm):
    inverse = np.argsort(perm)  # old index -> new index
    return vertices[..., perm, :], inverse[faces]


def _milder(motion, rng: np.random.Generator, share: float):
    """`motion` (exploring) scaled towards rest by a factor uniform in [0, 1], with probability `share`."""
    scaled, scale = rng.uniform() < share, float(rng.uniform())
    return type(motion)(EXPLORE, {**motion.params, "scale": scale}) if scaled else motion


def make_triplet(config: TripletConfig, index: int) -> Triplet:
    """The sample `index` of a split (plain numpy API; see module docstring)."""
    if not 0 <= index < config.num_samples:
        raise IndexError(f"index {index} out of range for {config.num_samples} samples")
    dom = domain(config.domain)
    code, side, _ = SPLITS[config.split]
    families = getattr(dom, side)
    rng = np.random.default_rng([config.seed, code, index, *dom.seed_tag])
    # Drawn only when asked for, so samples without exploring motions keep their old streams.
    if config.explore_prob > 0 and rng.uniform() < config.explore_prob:
        families = (EXPLORE,)
    motion = dom.sample_motion(rng, families)
    start = float(rng.uniform(0.0, MAX_START))
    times = frame_times(config.frames, start, config.frame_step)
    shape_a, shape_b = _shapes(rng, config.split, config.seed, dom)
    tmpl_d = dom.template(config.driving_resolution)
    tmpl_t = dom.template(config.target_resolution)
    at_rest = rng.uniform() < config.target_rest_prob
    # The target's own pose always comes from the training families (exploring ones when the
    # driving motion explores): what varies between splits is the motion to transfer.
    target_motion = dom.sample_motion(rng, (EXPLORE,) if families == (EXPLORE,) else dom.seen)
    target_time = float(rng.uniform(0.0, MAX_START))
    if families == (EXPLORE,) and config.explore_sync > 0:
        sync = np.random.default_rng([config.seed, code, index, *dom.seed_tag, _SYNC_STREAM])
        motion, target_motion = (type(m)(EXPLORE, {**m.params, "sync": True}) if sync.uniform() < config.explore_sync
                                 else m for m in (motion, target_motion))
    if families == (EXPLORE,) and config.explore_mild > 0:
        # From a stream of its own, so every other draw stays what it was without it.
        mild = np.random.default_rng([config.seed, code, index, *dom.seed_tag, _MILD_STREAM])
        motion, target_motion = (_milder(m, mild, config.explore_mild) for m in (motion, target_motion))
    # From a stream of its own: a sample's every other draw (target, shapes, vertex orders) is
    # the same whatever driving_rest_prob is, so the same target can be scored both ways.
    still = (config.driving_rest_prob > 0 and np.random.default_rng(
        [config.seed, code, index, *dom.seed_tag, _STILL_STREAM]).uniform() < config.driving_rest_prob)
    if still:  # both bodies at rest in every frame: the target's pose is to be undone
        driving = np.repeat(centre(dom.shaped_rest(tmpl_d, shape_a)[0])[None], len(times), axis=0)
        gt = np.repeat(centre(dom.shaped_rest(tmpl_t, shape_b)[0])[None], len(times), axis=0)
    else:
        driving = centre(dom.pose(tmpl_d, shape_a, motion, times))
        gt = centre(dom.pose(tmpl_t, shape_b, motion, times))
    if at_rest:
        target = centre(dom.shaped_rest(tmpl_t, shape_b)[0])
    else:
        target = centre(dom.pose(tmpl_t, shape_b, target_motion, [target_time])[0])
    n1, n2 = tmpl_d.num_vertices, tmpl_t.num_vertices
    perm_d = rng.permutation(n1) if config.shuffle else np.arange(n1)
    perm_t = rng.permutation(n2) if config.shuffle else np.arange(n2)
    driving, faces_d = _permute(driving, tmpl_d.faces, perm_d)
    target, faces_t = _permute(target, tmpl_t.faces, perm_t)
    gt = gt[:, perm_t]
    if config.noise > 0:
        driving = driving + rng.normal(0.0, config.noise, size=driving.shape)
    info = {
        "family": motion.family, "params": motion.params, "start": start,
        "driving_shape": shape_a.to_dict(), "target_shape": shape_b.to_dict(),
        "target_at_rest": bool(at_rest),
    }
    if still:  # no motion was transferred: the family drawn is not the sample's
        info.update(family="rest", driving_at_rest=True)
    return Triplet(driving, target, gt, faces_d, faces_t, perm_d, perm_t, info)


def driving_rest(config: TripletConfig, triplet: Triplet) -> np.ndarray:
    """The sample's driving body at rest (N1, 3), metres, centred, in its driving vertex order.

    What `lart_mini`'s `transfer(driving_rest=...)` takes: the driving identity's shaped rest
    mesh, which every driving frame of the sample is posed from.

    Raises:
        ValueError: a triplet read back from a cache, whose info holds no shapes.
    """
    if "driving_shape" not in triplet.info:
        raise ValueError("this triplet's info holds no driving shape (a cached triplet): make it with make_triplet")
    dom = domain(config.domain)
    rest = dom.shaped_rest(dom.template(config.driving_resolution), dom.shape(**triplet.info["driving_shape"]))[0]
    return centre(rest)[triplet.driving_perm]


def save_triplet(path: Path, triplet: Triplet) -> None:
    """Write a triplet as .npz atomically (temporary file, then rename)."""
    arrays = {k: v for k, v in asdict(triplet).items() if k != "info"}
    arrays["info"] = np.array(repr(triplet.info))
    with atomic_open(path) as fh:
        np.savez_compressed(fh, **arrays)


def load_triplet(path: Path) -> Triplet:
    """Read a triplet written by `save_triplet` (info comes back as its repr string)."""
    with np.load(path) as data:
        fields = {k: data[k] for k in data.files if k != "info"}
        return Triplet(**fields, info={"repr": str(data["info"])})


class TripletDataset(Dataset):
    """A torch Dataset of triplets: each item a dict of float32 / int64 tensors.

    Keys: driving (T, N1, 3), target (N2, 3), ground_truth (T, N2, 3), target_faces (F2, 3),
    driving_faces (F1, 3). With `cache_dir`, samples are kept as .npz files and read back.
    """

    def __init__(self, config: TripletConfig | None = None, cache_dir: str | Path | None = None, **overrides):
        self.config = replace(config or TripletConfig(), **overrides)
        self.cache_dir = None if cache_dir is None else Path(cache_dir)

    def __len__(self) -> int:
        return self.config.num_samples

    def triplet(self, index: int) -> Triplet:
        if self.cache_dir is None:
            return make_triplet(self.config, index)
        path = self.cache_dir / f"{_config_key(self.config)}-{index:07d}.npz"
        if path.exists():
            return load_triplet(path)
        trip = make_triplet(self.config, index)
        save_triplet(path, trip)
        return trip

    def __getitem__(self, index: int) -> dict:
        return self.tensors(self.triplet(index))

    @staticmethod
    def tensors(t: Triplet) -> dict:
        """A triplet as the dict of float32 / int64 tensors that items are (see the class)."""
        f32 = lambda a: torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))  # noqa: E731
        return {
            "driving": f32(t.driving), "target": f32(t.target), "ground_truth": f32(t.ground_truth),
            "driving_faces": torch.from_numpy(t.driving_faces.astype(np.int64)),
            "target_faces": torch.from_numpy(t.target_faces.astype(np.int64)),
        }


def _config_key(config: TripletConfig) -> str:
    return hashlib.sha256(repr(config).encode()).hexdigest()[:12]
