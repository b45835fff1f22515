"""`ship`: a released candidate replaces the shipped checkpoint, which is kept as the next version."""
import json

import pytest
import torch
from helpers import TINY

from lart_mini import LART, LARTConfig
from lart_mini.meshes.validate import InputError
from lart_mini.pipeline.checkpoint import file_sha256, read_checkpoint, save_checkpoint
from lart_mini.pipeline.run_config import TrainConfig, jsonable, lineage
from lart_mini.pipeline.shipping import RELEASE_SUFFIXES, ship
from lart_mini.pipeline.weight_mix import run_start


def _release(folder, stem, seed, **train):
    """What `lart-mini release` writes for a TINY model trained with these settings."""
    torch.manual_seed(seed)
    tc = jsonable(TrainConfig(seed=seed, **train))
    save_checkpoint(folder / f"{stem}.pt", LART(LARTConfig(**TINY)), 10, {"train_config": tc, "seen": seed})
    (folder / f"{stem}.eval.json").write_text(json.dumps({"train_config": tc, "seen": seed}))
    (folder / f"{stem}.eval.md").write_text(f"seen {seed}\n")
    (folder / f"{stem}.log.jsonl").write_text(json.dumps({"step": 10, "seed": seed}) + "\n")


def _config(path, comment, **train):
    path.write_text(json.dumps({"comment": comment, "model": TINY, "train": train}, indent=2))


@pytest.fixture
def folders(tmp_path):
    """A shipped `toy` trained from scratch (seed 1) and a candidate `toy_next` fine-tuned from it."""
    ckpts, configs = tmp_path / "checkpoints", tmp_path / "configs"
    ckpts.mkdir(), configs.mkdir()
    _release(ckpts, "toy", 1)
    _config(configs / "toy.json", "The shipped checkpoint: toy from scratch.", seed=1)
    _release(ckpts, "toy_next", 2, init_from="toy.pt", init_mix=0.25)  # the release applied --init-mix 0.25
    _config(tmp_path / "draft.json", "draft", seed=2, init_from="toy.pt")
    return ckpts, configs, tmp_path / "draft.json"


def _snapshot(*folders):
    return {p: p.read_bytes() for f in folders for p in sorted(f.rglob("*")) if p.is_file()}


def test_ship_keeps_the_old_checkpoint_as_the_next_version_and_the_chain_whole(folders):
    ckpts, configs, draft = folders
    old = {s: (ckpts / f"toy{s}").read_bytes() for s in RELEASE_SUFFIXES if s != ".pt"}
    old_weights = read_checkpoint(ckpts / "toy.pt")["model"]
    new_weights = read_checkpoint(ckpts / "toy_next.pt")["model"]
    draft_text = draft.read_text()

    assert ship("toy_next", "toy", draft, "toy_v1 fine-tuned.", ckpts, configs) == "toy_v1"

    assert not any((ckpts / f"toy_next{s}").exists() for s in RELEASE_SUFFIXES)
    for s, content in old.items():
        assert (ckpts / f"toy_v1{s}").read_bytes() == content
    torch.testing.assert_close(read_checkpoint(ckpts / "toy_v1.pt")["model"], old_weights, rtol=0, atol=0)
    shipped = read_checkpoint(ckpts / "toy.pt")
    torch.testing.assert_close(shipped["model"], new_weights, rtol=0, atol=0)
    assert shipped["metrics"]["train_config"]["init_from"] == "toy_v1.pt"
    assert json.loads((ckpts / "toy.eval.json").read_text())["train_config"]["init_from"] == "toy_v1.pt"
    assert (ckpts / "toy.eval.md").read_text() == "seen 2\n"

    config = json.loads((configs / "toy.json").read_text())
    assert config["comment"] == "toy_v1 fine-tuned."
    assert config["train"] == {"seed": 2, "init_from": "toy_v1.pt", "init_mix": 0.25}
    retired = json.loads((configs / "toy_v1.json").read_text())
    assert retired["comment"] == "toy_v1 (shipped before toy): toy from scratch."
    assert retired["train"] == {"seed": 1}
    assert draft.read_text() == draft_text  # the user's draft is only read
    assert lineage("toy", configs) == ["toy_v1", "toy"]

    # The next fine-tune retires this one as toy_v2, and the chain grows by one.
    _release(ckpts, "toy_next", 3, init_from="toy.pt")
    _config(draft, "draft", seed=3, init_from="toy.pt")
    assert ship("toy_next", "toy", draft, "toy_v2 fine-tuned.", ckpts, configs) == "toy_v2"
    assert lineage("toy", configs) == ["toy_v1", "toy_v2", "toy"]
    assert "init_mix" not in json.loads((configs / "toy.json").read_text())["train"]
    assert read_checkpoint(ckpts / "toy_v2.pt")["metrics"]["train_config"]["init_from"] == "toy_v1.pt"


def test_ship_refuses_a_draft_that_is_not_the_candidates_and_moves_nothing(folders):
    ckpts, configs, draft = folders
    _config(draft, "draft", seed=5, init_from="toy.pt")  # another seed than the candidate's run
    before = _snapshot(ckpts, configs, draft.parent)
    with pytest.raises(InputError, match="not the config"):
        ship("toy_next", "toy", draft, "x", ckpts, configs)
    assert _snapshot(ckpts, configs, draft.parent) == before


def test_ship_names_a_missing_release_file_and_moves_nothing(folders):
    ckpts, configs, draft = folders
    (ckpts / "toy_next.eval.md").unlink()
    before = _snapshot(ckpts, configs, draft.parent)
    with pytest.raises(FileNotFoundError, match="toy_next.eval.md"):
        ship("toy_next", "toy", draft, "x", ckpts, configs)
    assert _snapshot(ckpts, configs, draft.parent) == before


def test_ship_refuses_stray_files_where_a_first_release_would_go(folders):
    ckpts, configs, draft = folders
    for s in RELEASE_SUFFIXES:
        (ckpts / f"toy{s}").rename(ckpts / f"other{s}")
    before = _snapshot(ckpts, configs, draft.parent)
    with pytest.raises(InputError, match="toy.json"):  # toy's config is left without its checkpoint
        ship("toy_next", "toy", draft, "x", ckpts, configs)
    assert _snapshot(ckpts, configs, draft.parent) == before


def test_the_ship_command_ships_and_answers_bad_input_with_a_clear_error(folders, monkeypatch, capsys):
    import lart_mini.pipeline.inference
    import lart_mini.pipeline.run_config
    from lart_mini.cli import main as cli

    ckpts, configs, draft = folders
    monkeypatch.setattr(lart_mini.pipeline.inference, "CHECKPOINTS", ckpts)
    monkeypatch.setattr(lart_mini.pipeline.run_config, "CONFIGS", configs)
    before = _snapshot(ckpts, configs)
    assert cli(["ship", "toy_nxt", "toy", "--config", str(draft), "--comment", "c"]) == 2
    assert "toy_nxt.pt is missing" in capsys.readouterr().err
    assert _snapshot(ckpts, configs) == before
    assert cli(["ship", "toy_next", "toy", "--config", str(draft), "--comment", "c"]) == 0
    assert "now toy_v1" in capsys.readouterr().out
    assert lineage("toy", configs) == ["toy_v1", "toy"]


def test_a_run_started_from_the_candidate_before_it_shipped_still_finds_its_start(folders):
    # ship rewrites the candidate (its init_from renamed), so the bytes a run that began from the
    # candidate recorded are gone; the rewritten file keeps their digest for run_start
    ckpts, configs, draft = folders
    began_from = file_sha256(ckpts / "toy_next.pt")
    (ckpts / "stray.pt").write_bytes(b"not a checkpoint")  # a foreign file beside them is passed over
    ship("toy_next", "toy", draft, "toy_v1 fine-tuned.", ckpts, configs)
    assert file_sha256(ckpts / "toy.pt") != began_from  # rewritten
    assert run_start(str(ckpts / "toy_next.pt"), began_from) == ckpts / "toy.pt"
    with pytest.raises(InputError, match="start is gone"):
        run_start(str(ckpts / "toy_next.pt"), "0" * 64)
