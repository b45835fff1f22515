"""`lart-mini bench` at its smallest size (a smoke check, no time assertions), FLOP counts, CUDA path."""
import json
import math

import pytest
import torch

from lart_mini import LART, LARTConfig
from lart_mini.bench.experiments import memory_fit, run_bench
from lart_mini.cli import main as cli
from lart_mini.bench.flops import model_flops
from lart_mini.bench.speed import layer_matmul_flops
from lart_mini.pipeline.inference import transfer


def _profiled_matmul_flops(model, driving, target):
    from torch.nn.attention import SDPBackend, sdpa_kernel
    from torch.profiler import ProfilerActivity, profile

    # The math backend runs attention as bmm, which the profiler counts; a fused (flash)
    # kernel, chosen when values are as wide as keys, is invisible to it.
    with torch.inference_mode(), sdpa_kernel([SDPBackend.MATH]), \
            profile(activities=[ProfilerActivity.CPU], with_flops=True, record_shapes=True) as prof:
        model(driving, target)
    return layer_matmul_flops(prof)


@pytest.mark.parametrize("config", [LARTConfig(use_temporal=False, max_keys=64), LARTConfig.npt_baseline(),
                                    LARTConfig(use_temporal=False, max_keys=1000, channels=64)],
                         ids=["attention-subsampled", "npt", "attention-all-keys"])
def test_flops_from_layer_sizes_equal_what_the_profiler_counts(config):
    torch.manual_seed(0)
    model = LART(config).eval()
    driving, target = torch.randn(1, 3, 300, 3), torch.randn(1, 500, 3)
    assert model_flops(config, 300, 500, 3)["total"] == _profiled_matmul_flops(model, driving, target)


def test_flops_of_the_temporal_transformer_are_a_negligible_remainder():
    # The profiler does not see inside the fused Transformer layer in inference; the count
    # with it switched on must still agree to 0.1 %.
    torch.manual_seed(0)
    config = LARTConfig(max_keys=64)
    counted = _profiled_matmul_flops(LART(config).eval(), torch.randn(1, 3, 300, 3), torch.randn(1, 500, 3))
    assert model_flops(config, 300, 500, 3)["total"] == pytest.approx(counted, rel=1e-3)


def test_flops_grow_linearly_in_the_target_size():
    f = [model_flops(LARTConfig(), 6890, n, 3)["total"] for n in (1000, 2000, 3000)]
    assert f[2] - f[1] == f[1] - f[0] > 0


def test_memory_fit_tells_linear_from_quadratic():
    n = [1000, 2000, 4000, 8000, 16000, 28000]
    linear = memory_fit([{"n2": x, "peak_mib": 400 + 0.05 * x} for x in n])
    quadratic = memory_fit([{"n2": x, "peak_mib": 400 + 4e-6 * x * x} for x in n])
    assert linear["quadratic_share"] < 1e-6
    assert quadratic["quadratic_share"] > 0.5


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bench")
    return tmp, run_bench("smoke", tmp / "out", tmp / "work", progress=False)


def test_smoke_bench_writes_every_table(smoke):
    tmp, result = smoke
    saved = json.loads((tmp / "out" / "bench.json").read_text())
    assert saved["machine"]["torch"] == torch.__version__ and saved["machine"]["threads"] >= 1
    methods = {r["method"] for r in saved["quality"]}
    assert methods == {"no motion", "NPT-style (per frame)", "LART single frame", "LART without metric loss", "LART"}
    assert len(saved["quality"]) == 10 and all(math.isfinite(r["pmd"]) and r["pmd"] > 0 for r in saved["quality"])
    assert {r["method"] for r in saved["interp"]} >= {"latent interpolation", "linear driving, then transfer"}
    noise = [r["noisy_pmd"] for r in saved["denoise"]]
    assert noise[0] == 0 and noise == sorted(noise)  # more noise, farther from the clean sequence
    row = saved["speed"]["sizes"][0]
    assert row["n2"] == 1000 and row["ms_per_frame"] > 0 and row["gflop_per_frame"] > 0
    assert row["peak_mib"] is None or row["peak_mib"] > row["rss_before_mib"] > 0
    assert saved["speed"]["matmul_gflops"] > 0
    ts = saved["training_speed"]["rows"]
    assert [r["decode_vertices"] for r in ts] == [0, 400]
    assert all(r["data_s"] > 0 and r["model_s"] > 0 and r["samples_per_s"] > 0 for r in ts)
    md = (tmp / "out" / "bench.md").read_text()
    for heading in ("## Quality", "## Interpolation", "## Denoising", "## Speed", "## Settings tried",
                    "## Training speed"):
        assert heading in md
    assert "| LART | " in md


def test_bench_refuses_to_overwrite_a_result(smoke, capsys):
    tmp, _ = smoke
    before = (tmp / "out" / "bench.json").read_bytes()
    code = cli(["bench", "--budget", "smoke", "--out", str(tmp / "out"), "--work", str(tmp / "work"), "--quiet"])
    assert code == 2 and "--force" in capsys.readouterr().err
    assert (tmp / "out" / "bench.json").read_bytes() == before


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device here")
def test_cuda_transfer_matches_the_cpu():
    torch.manual_seed(0)
    model = LART(LARTConfig(max_keys=64)).eval()
    with torch.no_grad():
        model.attention.gamma.fill_(0.5)
    driving, target = torch.randn(5, 300, 3) * 0.3, torch.randn(400, 3) * 0.3
    cpu = transfer(model, driving, target)
    gpu = transfer(model.cuda(), driving, target)
    assert gpu.is_cuda
    torch.testing.assert_close(gpu.cpu(), cpu, rtol=1e-3, atol=1e-4)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device here")
def test_cuda_training_runs(tmp_path):
    from lart_mini.pipeline.training import TrainConfig, train_model

    model, ckpt = train_model(LARTConfig(channels=16, encoder_widths=(8, 8), temporal_heads=2),
                              TrainConfig(steps=2, batch_size=2, device="cuda"), tmp_path / "run", progress=False)
    assert next(model.parameters()).is_cuda and ckpt.exists()


def test_bench_speed_reports_ratios_measured_in_one_run(tmp_path):
    import json

    from lart_mini.bench.transfer_speed import npt_size_config, run
    from lart_mini.network.model import LART

    assert 5.5e6 < sum(p.numel() for p in LART(npt_size_config()).parameters()) < 6.5e6  # NPT's published widths
    result = run(tmp_path, frames=1, repeats=1, sizes=(1_000,), reference=1_500)
    assert [r["n2"] for r in result["lart"]] == [1_000, 1_500]  # the reference size is always timed
    ref = result["lart"][1]
    turns = result["in_turns"]
    assert result["speedup_vs_peer"] == turns["ms_per_frame"]["peer"] / turns["ms_per_frame"]["lart"]
    assert turns["rounds"] == 2 and result["gemm_gflops"] == turns["gemm_gflops"] > 0
    assert all(v >= 1 for v in turns["spread"].values())
    assert ref["ms_per_1000_vs_reference"] == 1.0 and 0 < ref["gemm_share"] == ref["gflops"] / result["gemm_gflops"]
    assert ref["executed_gflop_per_frame"] > 0 and ref["executed_gemm_share"] == ref["executed_gflops"] / result["gemm_gflops"]
    assert sorted(result["stages"]) == ["decoding", "driving frames", "key sampling", "surface weights", "target"]
    assert all(v > 0 for v in result["stages"].values())
    saved = json.loads((tmp_path / "bench-speed.json").read_text())
    assert saved["machine"]["cpu"] and saved["machine"]["threads"] >= 1
    assert f"x{result['speedup_vs_peer']:.1f} faster" in (tmp_path / "bench-speed.md").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench-speed.json", "bench-speed.md"]  # inputs removed


def test_gpu_bench_times_every_model_precision_and_chunking(tmp_path):
    # on the CPU here (the script picks CUDA where there is one), at a small size
    from lart_mini.bench.gpu_speed import markdown, measure, write

    result = measure("cpu", sizes=(300,), frames=3, repeats=1)
    rows = {(r["model"], r["precision"], r["chunks"]): r for r in result["rows"]}
    assert sorted(rows) == sorted((m, p, c) for m in ("lart", "npt_size_peer") for p in ("fp32", "bf16")
                                  for c in ("default", "whole"))
    assert all(r["ms_per_frame"] > 0 and r["n2"] == 300 for r in rows.values())
    for model in ("lart", "npt_size_peer"):
        assert rows[model, "fp32", "default"]["change_vs_fp32_default_m"] == 0
        assert rows[model, "fp32", "whole"]["change_vs_fp32_default_m"] < 1e-4  # chunking: rounding only
        assert rows[model, "bf16", "default"]["change_vs_fp32_default_m"] > 1e-4  # autocast really ran
    write(tmp_path, result)
    assert json.loads((tmp_path / "bench-gpu.json").read_text())["rows"] == result["rows"]
    assert (tmp_path / "bench-gpu.md").read_text() == markdown(result)
    assert markdown(result).count("| lart |") == 4


def test_the_gpu_fine_tune_is_sized_to_its_budget_and_is_an_ordinary_resumable_run(tmp_path):
    # on the CPU here, a tiny model: what is checked is the plan, not a speed
    from helpers import TINY
    from lart_mini.bench.gpu_train import DEFAULT_CONFIG, plan_steps, seconds_per_step, train_for
    from lart_mini.pipeline.checkpoint import read_checkpoint
    from lart_mini.pipeline.run_config import CONFIGS

    assert plan_steps(100.0, 0.3) == 333 and plan_steps(100.0, 0.3, max_steps=50) == 50
    with pytest.raises(ValueError, match="no step fits: 10 s left at 20.00 s per step"):
        plan_steps(10.0, 20.0)
    log = tmp_path / "log.jsonl"
    rows = [(10, 9.0), (20, 10.0), (30, 11.5), (40, 13.0)]
    log.write_text("".join(json.dumps({"step": s, "elapsed_s": t}) + "\n" for s, t in rows))
    assert seconds_per_step(log) == pytest.approx(0.15)  # rows 20 -> 40: the warm-up half left out

    # the packaged GPU config is a fine-tune of the shipped checkpoint with its network
    shipped = json.loads((CONFIGS / "lart_small.json").read_text())
    prepared = json.loads(DEFAULT_CONFIG.read_text())
    assert prepared["model"] == shipped["model"] and prepared["train"]["init_from"] == "lart_small.pt"

    config = tmp_path / "tiny.json"
    config.write_text(json.dumps({"model": TINY, "train": {"steps": 1, "batch_size": 1, "checkpoint_every": 100,
                                                           "log_every": 1}}))
    out = tmp_path / "gpu"
    result = train_for(out, seconds=600, config=config, device="cpu", probe_steps=4, max_steps=5)
    assert result["steps"] == 5  # 600 s holds far more tiny steps: the cap decides
    payload = read_checkpoint(result["checkpoint"])
    assert payload["step"] == 5 and payload["train_config"]["steps"] == 5  # the schedule spans the plan
    assert payload["train_config"]["checkpoint_every"] == 1  # about ten checkpoints
    assert json.loads((out / "plan.json").read_text()) == result
    assert [json.loads(x)["step"] for x in (out / "run" / "log.jsonl").read_text().splitlines()] == [1, 2, 3, 4, 5]
    with pytest.raises(FileExistsError, match="resume it with lart-mini train --resume"):
        train_for(out, seconds=600, config=config, device="cpu", probe_steps=4, max_steps=5)
