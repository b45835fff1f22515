"""Weight-space averaging of a fine-tune with its start (`TrainConfig.init_mix`), as a release applies it.

A fine-tune and the checkpoint it started from are two points of one training path; the
weights between them, (1 - w) x the fine-tune's + w x the start's, can score better than
either end (WiSE-FT, Wortsman et al. 2022). `lart-mini release` and `train_lineage` ship
that point; a run's last.pt always stays its last step's exact state.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import torch

from lart_mini.meshes.validate import InputError
from lart_mini.network.model import LART
from .checkpoint import (SHA_BEFORE_SHIP, CheckpointError, checkpoint_path, file_sha256, load_model,
                         read_checkpoint, train_settings_of)
from .run_config import TrainConfig


def mix_weights(model: LART, other: dict, weight: float) -> LART:
    """Set `model`'s weights to (1 - weight) x its own + weight x `other`'s (a state dict).

    Interpolating two points of one fine-tuning path: both must come from the same network
    (same config), else an InputError names the parameters that do not match.
    """
    own = model.state_dict()
    if set(own) != set(other):
        raise InputError(f"cannot mix weights of two different networks: {sorted(set(own) ^ set(other))[:3]} "
                         f"are in one only")
    mixed = {}
    for name, value in own.items():
        theirs = other[name].to(value.device)
        if theirs.shape != value.shape:
            raise InputError(f"cannot mix weights: {name} is {tuple(value.shape)} here, {tuple(theirs.shape)} there")
        mixed[name] = torch.lerp(value, theirs.to(value.dtype), weight) if value.is_floating_point() else value
    model.load_state_dict(mixed)
    return model


def released_model(checkpoint: str | Path, init_mix: float | None = None) -> tuple[LART, dict, TrainConfig]:
    """A finished run's model as it ships: its checkpoint's weights, mixed by its init_mix.

    Args:
        checkpoint: the run's last.pt.
        init_mix: None keeps the run's own setting; w replaces it (w > 0 gives
            (1 - w) x the trained weights + w x those of its init_from).

    Returns:
        (model in eval mode, the checkpoint's payload, its settings with that init_mix).

    Raises:
        InputError: init_mix outside [0, 1), or > 0 for a run without init_from.
    """
    model, payload = load_model(checkpoint)
    tc = train_settings_of(payload)
    if init_mix is not None:
        try:
            tc = replace(tc, init_mix=init_mix)  # TrainConfig checks the range
        except ValueError as err:
            raise InputError(f"init_mix: {err}") from err
    if tc.init_mix > 0:
        start = run_start(tc.init_from, payload["metrics"].get("init_from_sha256"))
        mix_weights(model, read_checkpoint(start)["model"], tc.init_mix)
    return model, payload, tc


def run_start(init_from: str, sha256: str | None) -> Path:
    """The checkpoint file a run started from, even after its name was handed on.

    A fine-tune names its start, often a shipped name ("lart_small.pt"); when a newer model
    ships under that name (`lart-mini ship`), the start becomes a retired version beside it
    (lart_small_v17.pt). Runs record the start's SHA-256 (`training.train_model`): the file
    with it, in the folder the name resolves to, is the start; or the file that `ship` rewrote
    from it (a start that was a candidate when the run began), which keeps the old digest.

    Args:
        init_from: the run's init_from. sha256: its recorded digest, or None (runs made
            before it was recorded: the name is taken as it resolves today).

    Raises:
        InputError: no file there has the recorded digest (the start was deleted or changed).
    """
    path = checkpoint_path(init_from)
    if sha256 is None or (path.is_file() and file_sha256(path) == sha256):
        return path
    files = sorted(path.parent.glob("*.pt"))
    for candidate in files:
        if file_sha256(candidate) == sha256:
            return candidate
    # a start that shipped after the run began was rewritten by `ship`, which kept the old digest
    for candidate in files:
        try:
            if read_checkpoint(candidate)["metrics"].get(SHA_BEFORE_SHIP) == sha256:
                return candidate
        except CheckpointError:  # a foreign or truncated .pt beside the checkpoints is not the start
            continue
    raise InputError(f"the run started from {init_from} with SHA-256 {sha256[:12]}..., but {path} now holds "
                     f"another checkpoint and no .pt file in {path.parent} has that digest: the start is gone, "
                     f"so its weights cannot be mixed back")
