"""Checkpoints: config, step, metrics and a format version inside; atomic writes; safe loads.

A checkpoint is a plain dict of tensors and JSON-like values, loaded with
`torch.load(weights_only=True)`, so opening a file never runs code from it.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import torch

from data_gen.atomic import atomic_open

from lart_mini.network.config import LARTConfig
from lart_mini.network.model import LART
from .run_config import TrainConfig, jsonable

FORMAT_VERSION = 1
_KIND = "lart_mini.checkpoint"  # the format's name, kept when the module moved


#: The shipped checkpoints, their logs and evaluations, inside the package.
CHECKPOINTS = Path(str(resources.files("lart_mini") / "checkpoints"))


def shipped(name: str) -> Path:
    """The path of a checkpoint shipped in lart_mini/checkpoints, named with or without ".pt".

    Raises FileNotFoundError naming the shipped checkpoints when there is none of that name.
    """
    path = CHECKPOINTS / (name if name.endswith(".pt") else f"{name}.pt")
    if not path.is_file():
        names = ", ".join(sorted(p.stem for p in CHECKPOINTS.glob("*.pt")))
        raise FileNotFoundError(f"no shipped checkpoint {name!r}; the package ships: {names}")
    return path


def checkpoint_path(path: str | Path) -> Path:
    """A path as given (one with a folder, or an existing file), or else a shipped checkpoint's name."""
    path = Path(path)
    return path if path.exists() or path.parent != Path(".") else shipped(str(path))


#: The metrics key under which `ship` keeps a checkpoint's SHA-256 from before it rewrote the
#: file (its init_from renamed), so runs that started from the older bytes still find it.
SHA_BEFORE_SHIP = "sha256_before_ship"


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, hex: which checkpoint a name stood for when it was read."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used: truncated, foreign, or of another version."""


def save_checkpoint(path: str | Path, model: LART, step: int = 0, metrics: dict | None = None,
                    **extra) -> Path:
    """Write model weights, config, step and metrics (plus `extra` state) atomically.

    The file is written next to `path` under a temporary name, flushed, then renamed over
    `path`: a crash mid-write leaves the previous checkpoint intact.
    """
    path = Path(path)
    payload = {
        "kind": _KIND,
        "format_version": FORMAT_VERSION,
        "config": model.config.to_dict(),
        "step": int(step),
        "metrics": dict(metrics or {}),
        "model": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        **extra,
    }
    with atomic_open(path) as fh:
        torch.save(payload, fh)
    return path


def read_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict:
    """Load a checkpoint dict, with clear errors for missing, truncated or foreign files."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises several types for corrupt zips and pickles
        raise CheckpointError(f"{path} is not a readable checkpoint (truncated or not a torch file): {err}") from None
    if not isinstance(payload, dict) or payload.get("kind") != _KIND:
        raise CheckpointError(f"{path} is a torch file but not a lart_mini checkpoint")
    if payload.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(
            f"{path} has checkpoint format {payload.get('format_version')}, this lart_mini reads {FORMAT_VERSION}"
        )
    return payload


def config_of(payload: dict) -> LARTConfig:
    """The model config a checkpoint was trained with.

    Checkpoints written before `LARTConfig.norm_weights` existed were trained with plain
    vertex averages in their norms, so a missing field means "vertex", not today's default;
    likewise a missing `reconstruction` means the plain MSE they were trained with ("raw").
    """
    return LARTConfig.from_dict({"norm_weights": "vertex", "reconstruction": "raw", **payload["config"]})


def train_config_of(payload: dict) -> dict:
    """The training settings a checkpoint records: a run's own, or a released one's (under metrics)."""
    return payload.get("train_config") or payload.get("metrics", {}).get("train_config") or {}


def train_settings_of(payload: dict) -> TrainConfig:
    """`train_config_of` as a TrainConfig; settings added since the checkpoint was written are at their defaults."""
    return TrainConfig.from_dict({**jsonable(TrainConfig()), **train_config_of(payload)})


def domain_of(payload: dict) -> str:
    """The body domain a checkpoint was trained on ("human" when it does not say)."""
    return train_config_of(payload).get("domain", "human")


def load_model(path: str | Path, map_location: str | torch.device = "cpu") -> tuple[LART, dict]:
    """Rebuild the model from a checkpoint's config and weights; returns (model in eval mode, payload)."""
    payload = read_checkpoint(path, map_location)
    model = LART(config_of(payload))
    model.load_state_dict(payload["model"])
    return model.to(map_location).eval(), payload
