"""torchrun + DistributedDataParallel on the CPU (gloo): two ranks end with identical weights."""
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from lart_mini.network.config import LARTConfig
from lart_mini.pipeline.batches import batch_indices
from lart_mini.pipeline.training import train_model

sys.path.insert(0, str(Path(__file__).parent))
from ddp_worker import CONFIG, TINY  # noqa: E402


def test_batch_indices_give_each_rank_its_own_shard():
    seen = [i for step in range(5) for rank in range(3) for i in batch_indices(step, 4, rank, 3)]
    assert len(seen) == len(set(seen)) == 60          # no sample drawn twice across ranks and steps
    assert sorted(seen) == list(range(60))            # and none skipped
    assert batch_indices(7, 4) == list(range(28, 32))  # one process: the old step * B rule


@pytest.fixture(scope="module")
def ddp_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ddp")
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
           str(Path(__file__).parent / "ddp_worker.py"), str(tmp / "run"), str(tmp)]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return tmp


def test_two_cpu_ranks_end_with_identical_weights(ddp_run):
    a = torch.load(ddp_run / "rank0.pt", weights_only=True)
    b = torch.load(ddp_run / "rank1.pt", weights_only=True)
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
    torch.manual_seed(CONFIG.seed)
    from lart_mini import LART
    init = LART(LARTConfig(**TINY)).state_dict()
    assert any(not torch.equal(a[k], init[k]) for k in a)  # they trained, not just started alike
    rows = [json.loads(line) for line in (ddp_run / "run" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2, 3]           # one log, written once (rank 0)
    assert torch.load(ddp_run / "run" / "last.pt", weights_only=True)["metrics"]["world_size"] == 2


def test_two_ranks_equal_one_process_with_their_joint_batch(ddp_run, tmp_path):
    torch.set_num_threads(1)
    torch.set_default_dtype(torch.float64)  # as the ranks (ddp_worker.py): no float32 rounding to amplify
    try:
        single, _ = train_model(LARTConfig(**TINY), replace(CONFIG, batch_size=2), tmp_path / "one", progress=False)
    finally:
        torch.set_default_dtype(torch.float32)
    # The first step starts from the same weights, so the rank-averaged loss of the two
    # shards must be the loss of the joint batch: this pins down which samples each rank drew.
    first = [json.loads((d / "log.jsonl").read_text().splitlines()[0]) for d in (ddp_run / "run", tmp_path / "one")]
    for term in ("rec", "edge", "total"):
        assert first[0][term] == pytest.approx(first[1][term], rel=1e-5), term
    # After 3 Adam steps, in float64: 1% of one step (lr = 1e-2) tells a wrong shard
    # (differences ~lr), and float64 rounding stays far below it on any CPU.
    ddp = torch.load(ddp_run / "rank0.pt", weights_only=True)
    for k, v in single.state_dict().items():
        torch.testing.assert_close(ddp[k], v, rtol=0, atol=1e-2 * CONFIG.lr, msg=lambda m, k=k: f"{k}: {m}")


def test_resume_refuses_another_world_size(ddp_run, tmp_path):
    import shutil

    shutil.copytree(ddp_run / "run", tmp_path / "run")
    with pytest.raises(ValueError, match="processes"):
        train_model(LARTConfig(**TINY), CONFIG, tmp_path / "run", resume=True, progress=False)
