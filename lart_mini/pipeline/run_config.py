"""How a run is configured: TrainConfig, the run-config JSON files, the device.

A run config (lart_mini/configs/<name>.json) is {"comment", "model": LARTConfig fields,
"train": TrainConfig fields}; `lart-mini train --config <name>` reads it, and a checkpoint
stores both halves, so a run resumes only with the settings it started with.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import torch

from lart_mini.network.config import LARTConfig

CONFIGS = Path(__file__).resolve().parents[1] / "configs"  # the shipped run configs


@dataclass
class TrainConfig:
    """How to train (the model's own sizes live in LARTConfig).

    Attributes:
        steps: optimiser steps in all: the schedule (milestones, phase 2) is laid out over
            them. batch_size: B.
        stop_at: None, or end the run after this many of its `steps` (a run stopped early
            and shipped as it stood, e.g. lart_small_v3; its schedule is still the full run's).
        lr: Adam's learning rate (the paper's 5e-5 is for 200 epochs; short CPU runs need more).
        milestones: fractions of `steps` where the learning rate is multiplied by `gamma`.
        phase2_start: fraction of `steps` after which phase 2 (metric loss, skipped frames) runs.
        frames: T per window; 1 is the single-frame ablation (no metric loss then).
        phase2_frame_step: frames skipped between window frames in phase 2 (30 fps).
        resolution: template resolution for driving and target. target_rest_prob: see TripletConfig.
        domain: "human", "quadruped" or "hand" (data_gen.domains).
        explore_prob: fraction of training samples whose motion sweeps every DOF's range
            (data_gen.explore) instead of a seen family; the rest are seen families.
        explore_mild: fraction of those exploring motions scaled towards rest by a random
            factor (see TripletConfig).
        explore_sync: fraction of those exploring motions whose DOF chains move as one, a
            neck and head turning together, a leg flexing at every joint (see TripletConfig).
        driving_rest_prob: fraction of training samples whose driving body stands at rest,
            so the target is to be brought to rest (see TripletConfig; an unposer's training).
        decode_vertices: S > 0 decodes only S target vertices per sample and step (whole
            1-rings around random seeds, `lart_mini.network.vertex_subset`), a speed setting; 0
            decodes all of them. Inference always decodes every vertex.
        init_from: None, or a checkpoint whose weights (same model config) start the run
            (fine-tuning a shipped model); the optimiser starts afresh.
        init_mix: w in [0, 1): the released weights are (1 - w) x the trained ones + w x
            init_from's (weight-space averaging of a fine-tune with its start, as in WiSE-FT,
            Wortsman et al. 2022). Like stop_at it never changes the run's trajectory:
            last.pt stays the last step's exact state, so a resume continues it;
            `lart-mini release` and `train_lineage` apply the mix.
        seed: data and initialisation seed.
        log_every, checkpoint_every: in steps.
        device: "auto" (CUDA when present), "cpu" or "cuda".
    """

    steps: int = 2000
    stop_at: int | None = None
    batch_size: int = 4
    lr: float = 5e-4
    milestones: tuple[float, ...] = (0.6, 0.85)
    gamma: float = 0.1
    phase2_start: float = 0.5
    frames: int = 3
    phase2_frame_step: int = 4
    resolution: str = "small"
    target_rest_prob: float = 0.5
    domain: str = "human"
    explore_prob: float = 0.0
    explore_mild: float = 0.0
    explore_sync: float = 0.0
    driving_rest_prob: float = 0.0
    decode_vertices: int = 0
    init_from: str | None = None
    init_mix: float = 0.0
    seed: int = 0
    log_every: int = 10
    checkpoint_every: int = 100
    device: str = "auto"

    def __post_init__(self):
        self.milestones = tuple(float(m) for m in self.milestones)
        if self.steps < 1 or self.batch_size < 1 or self.frames < 1:
            raise ValueError(f"steps, batch_size and frames must be >= 1, got {self.steps}, "
                             f"{self.batch_size}, {self.frames}")
        if self.stop_at is not None and not 1 <= self.stop_at <= self.steps:
            raise ValueError(f"stop_at must be in [1, steps = {self.steps}] or None, got {self.stop_at}")
        if not 0.0 <= self.init_mix < 1.0:
            raise ValueError(f"init_mix must be in [0, 1), got {self.init_mix}")
        if self.init_mix > 0 and self.init_from is None:
            raise ValueError("init_mix mixes the trained weights with init_from's: set init_from too")
        if self.decode_vertices < 0:
            raise ValueError(f"decode_vertices must be >= 0 (0 decodes every vertex), got {self.decode_vertices}")

    @classmethod
    def from_dict(cls, d: dict) -> "TrainConfig":
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"unknown train settings {sorted(unknown)}")
        return cls(**d)


def pick_device(name: str = "auto") -> torch.device:
    """CUDA when asked for or, with "auto", when one is present; else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def jsonable(tc: TrainConfig) -> dict:
    """The settings as plain JSON types (tuples become lists), as a checkpoint stores them."""
    return json.loads(json.dumps(asdict(tc)))



def load_run_config(path: str | Path) -> tuple[LARTConfig, TrainConfig]:
    """Read a run config JSON: {"model": {LARTConfig fields}, "train": {TrainConfig fields}}."""
    data = json.loads(Path(path).read_text())
    unknown = set(data) - {"model", "train", "comment"}
    if unknown:
        raise ValueError(f"{path}: unknown sections {sorted(unknown)}; expected model, train")
    return LARTConfig.from_dict(data.get("model", {})), TrainConfig.from_dict(data.get("train", {}))


def resolve_config(name: str) -> Path:
    """A run config by path, or by name from the package's configs/ folder."""
    path = Path(name)
    if path.is_file():
        return path
    packaged = CONFIGS / f"{name}.json"
    if packaged.is_file():
        return packaged
    raise FileNotFoundError(f"no run config {name!r} (neither a file nor one of lart_mini/configs/*.json)")


def lineage(name: str, configs: str | Path | None = None) -> list[str]:
    """The packaged runs behind config `name`, oldest first, `name` last.

    A config's `init_from` continues the chain when it is a bare shipped file name made by
    a config of the same name (``"lart_small_v3.pt"`` and configs/lart_small_v3.json); any
    other `init_from` (a path, or None) ends it.
    """
    configs = Path(configs) if configs is not None else CONFIGS
    chain = []
    while True:
        path = configs / f"{name}.json"
        if not path.is_file():
            raise FileNotFoundError(f"no run config {name!r} in {configs}")
        chain.append(name)
        init = load_run_config(path)[1].init_from
        parent = None if init is None else Path(init)
        if parent is None or parent.suffix != ".pt" or parent.name != init \
                or not (configs / f"{parent.stem}.json").is_file():
            return chain[::-1]
        name = parent.stem
