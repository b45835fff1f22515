"""Shipping a released fine-tune in place of the checkpoint it started from.

`lart-mini release RUN lart_small_next` puts a candidate beside the shipped checkpoint; when
it passes the rule fixed before its run (its seen PMD beats the shipped one's), `ship` makes
it the shipped `lart_small` and keeps the one it replaces, under the next free version name
(`lart_small_v14`), with its config, log and evaluation, so that `lineage("lart_small")` and
`train_lineage` still reach the whole chain. Every check runs before the first file moves;
no file is overwritten and the draft config the run was trained with is only read.
"""
from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import torch

from data_gen.atomic import atomic_open
from lart_mini.meshes.validate import InputError
from .checkpoint import CHECKPOINTS, SHA_BEFORE_SHIP, config_of, file_sha256, read_checkpoint, train_settings_of
from .run_config import CONFIGS, load_run_config

#: The files `lart-mini release` writes for one checkpoint name.
RELEASE_SUFFIXES = (".pt", ".eval.json", ".eval.md", ".log.jsonl")
_SHIPPED_LEAD = "The shipped checkpoint:"


def next_version(name: str, checkpoints: Path, configs: Path) -> str:
    """`name`_vK with K one above any version of `name` among the checkpoints or configs (v1 if none)."""
    pattern = re.compile(rf"{re.escape(name)}_v(\d+)")
    found = [int(m.group(1)) for p in [*checkpoints.iterdir(), *configs.iterdir()]
             if (m := pattern.fullmatch(p.name.split(".")[0]))]
    return f"{name}_v{max(found, default=0) + 1}"


def ship(candidate: str, name: str, draft: str | Path, comment: str,
         checkpoints: str | Path = CHECKPOINTS, configs: str | Path = CONFIGS) -> str | None:
    """Make the released `candidate` the shipped `name`; keep the old `name` as its next version.

    Args:
        candidate: stem of a release in `checkpoints` (its .pt, .eval.json, .eval.md, .log.jsonl).
        name: the shipped stem it replaces, e.g. "lart_small".
        draft: the run config the candidate was trained with; its model and train sections
            must be the candidate's own (init_mix aside, which the release may have set).
        comment: the new config's "comment": how the candidate was made and why it ships.
        checkpoints, configs: the folders (the package's by default).

    Returns:
        The retired name (e.g. "lart_small_v14"), or None when nothing was shipped as `name` yet.
        The candidate's files become `name`'s, its init_from "`name`.pt" becomes the retired
        name in the checkpoint (which then records its file's SHA-256 before the rewrite, for
        runs that started from the candidate), its evaluation and the new configs/`name`.json
        (written from the draft with the release's init_mix); the old config's comment now
        says it is retired.

    Raises:
        FileNotFoundError: a candidate file, or the draft, is missing.
        InputError: the draft does not describe the candidate, or the old checkpoint has no config.
    """
    checkpoints, configs, draft = Path(checkpoints), Path(configs), Path(draft)
    sources = [checkpoints / f"{candidate}{s}" for s in RELEASE_SUFFIXES]
    for path in [*sources, draft]:
        if not path.is_file():
            raise FileNotFoundError(f"cannot ship {candidate!r}: {path} is missing (made by lart-mini release)")
    payload = read_checkpoint(sources[0])
    model_config, draft_tc = load_run_config(draft)
    shipped_tc = train_settings_of(payload)
    if config_of(payload) != model_config or replace(draft_tc, init_mix=shipped_tc.init_mix) != shipped_tc:
        raise InputError(f"{draft} is not the config {candidate!r} was trained with (model or train settings differ)")

    current = [checkpoints / f"{name}{s}" for s in RELEASE_SUFFIXES]
    old_config = configs / f"{name}.json"
    retired = None
    if current[0].is_file():
        if not old_config.is_file():
            raise InputError(f"{current[0]} has no run config {old_config} to retire with it")
        retired = next_version(name, checkpoints, configs)
        for path in [*current, old_config]:
            if path.is_file():  # older releases may lack an eval.md
                path.rename(path.with_name(retired + path.name[len(name):]))
        retired_config = configs / f"{retired}.json"
        data = json.loads(retired_config.read_text())
        text = data.get("comment", "")
        lead = f"{retired} (shipped before {name}):"
        data["comment"] = lead + text[len(_SHIPPED_LEAD):] if text.startswith(_SHIPPED_LEAD) else f"{lead} {text}"
        retired_config.write_text(json.dumps(data, indent=2) + "\n")
    elif stray := [str(p) for p in [*current, old_config] if p.is_file()]:
        raise InputError(f"{', '.join(stray)} exist without {current[0]}; move them aside first")

    for source, dest in zip(sources, current):
        source.rename(dest)
    old_init = f"{name}.pt"
    new_init = f"{retired}.pt" if retired and shipped_tc.init_from == old_init else shipped_tc.init_from
    if new_init != shipped_tc.init_from:
        # A run started from the candidate before it shipped recorded these bytes' digest;
        # kept here, `run_start` still finds its start after the rewrite.
        payload["metrics"][SHA_BEFORE_SHIP] = file_sha256(current[0])
        payload["metrics"]["train_config"]["init_from"] = new_init
        with atomic_open(current[0]) as fh:
            torch.save(payload, fh)
        evaluation = json.loads(current[1].read_text())
        evaluation["train_config"]["init_from"] = new_init
        current[1].write_text(json.dumps(evaluation, indent=2))

    data = json.loads(draft.read_text())
    train = {**data.get("train", {}), "init_from": new_init}
    if shipped_tc.init_mix > 0:
        train["init_mix"] = shipped_tc.init_mix
    old_config.write_text(json.dumps({"comment": comment, "model": data.get("model", {}), "train": train},
                                     indent=2) + "\n")
    return retired
