"""The speed half of `lart-mini bench`: ms per frame, peak memory, roofline, settings tried.

Every target size is timed in a fresh process (``python -m lart_mini.bench.speed``), so its
peak memory is its own: the kernel's high-water mark (VmHWM) is reset just before the
transfer and read just after. On a GPU the CUDA allocator's peak is reported instead.

Glossary: T frames, N1 driving vertices, N2 target vertices.
"""
from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
import torch

from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.inference import transfer
from lart_mini.pipeline.run_config import pick_device
from .flops import model_flops


def _status_kib(field: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def _reset_peak_rss() -> bool:
    """Reset this process's resident high-water mark (Linux: write 5 to clear_refs)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def targets_of_size(target: np.ndarray, size: int) -> np.ndarray:
    """`size` vertices of a real surface: a fixed random subset (all of it when size >= N2)."""
    if size >= len(target):
        return target
    idx = np.sort(np.random.default_rng(0).choice(len(target), size, replace=False))
    return target[idx]


def time_once(fn, sync=None) -> float:
    """Seconds one call of `fn` takes; `sync` (e.g. torch.cuda.synchronize) runs on both
    sides so queued GPU work is counted where it belongs."""
    if sync is not None:
        sync()
    start = time.perf_counter()
    fn()
    if sync is not None:
        sync()
    return time.perf_counter() - start


def _median_time(fn, repeats: int, sync) -> float:
    return statistics.median(time_once(fn, sync) for _ in range(repeats))


def measure_size(checkpoint: str, inputs: str, size: int, repeats: int, threads: int) -> dict:
    """Time `transfer` on the saved sequence onto `size` target vertices; peak memory too."""
    torch.set_num_threads(threads)
    device = pick_device()
    model, _ = load_model(checkpoint, map_location=device)
    data = np.load(inputs)
    driving = torch.tensor(data["driving"])                        # (T, N1, 3)
    target = torch.tensor(targets_of_size(data["target"], size))   # (N2, 3)
    cuda = device.type == "cuda"
    sync = torch.cuda.synchronize if cuda else None
    if cuda:
        torch.cuda.reset_peak_memory_stats()
    rss_before, reset = _status_kib("VmRSS"), _reset_peak_rss()
    run = partial(transfer, model, driving, target)
    with torch.inference_mode():
        time_once(run, sync)  # warm-up, and the memory peak
        peak = (torch.cuda.max_memory_allocated() / 2**20 if cuda
                else (_status_kib("VmHWM") or 0) / 1024 if reset else None)
        seconds = _median_time(run, repeats, sync)
    T, N1 = driving.shape[:2]
    # The model's arithmetic from its layer sizes, each output frame counted once (only the
    # temporal mixing, C numbers a frame, is repeated where windows overlap) ...
    flops = model_flops(model.config, N1, size, T)["total"]
    # ... and what `transfer` really multiplies: less, since the decoder's first layer is
    # applied to the attention's K values instead of N2 latents, and each decoder block's
    # output Linears are merged with the Linear after it (`streaming`).
    executed = transfer_matmul_flops(model, driving, target)
    return {"n2": size, "n1": N1, "frames": T, "ms_per_frame": seconds / T * 1000,
            "peak_mib": peak, "rss_before_mib": (rss_before or 0) / 1024 if not cuda else None,
            "memory": "CUDA allocator peak" if cuda else "process peak RSS (VmHWM)",
            "gflop_per_frame": flops / T / 1e9, "gflops": flops / seconds / 1e9,
            "executed_gflop_per_frame": executed / T / 1e9, "executed_gflops": executed / seconds / 1e9}


MATMULS = ("aten::mm", "aten::addmm", "aten::bmm", "aten::baddbmm")


def layer_matmul_flops(prof) -> int:
    """FLOPs of a profile's matrix products, less the weighted sums over vertices.

    The norms' statistics are products of a row of surface shares with the features,
    (..., 1, N) @ (..., N, C) (`encoder.norm_statistics`): reductions, two FLOPs an
    element, not layers, so they are left out and the count compares with `model_flops`.
    The profile must have been recorded with ``record_shapes=True, with_flops=True``.
    """
    total = 0
    for e in prof.key_averages(group_by_input_shape=True):
        if e.key not in MATMULS:
            continue
        shapes = [sh for sh in e.input_shapes if len(sh) >= 2]
        # addmm / baddbmm take the bias first: the left factor is the second matrix then
        left = shapes[1] if e.key in ("aten::addmm", "aten::baddbmm") and len(shapes) >= 3 else shapes[0]
        if left[-2] != 1:
            total += e.flops
    return int(total)


def transfer_matmul_flops(model, driving: torch.Tensor, target: torch.Tensor) -> int:
    """FLOPs of the matrix multiplies one `transfer(model, driving, target)` executes (torch.profiler).

    Under the math attention backend, whose products the profiler sees (a fused kernel's
    are invisible to it); the count does not depend on the backend.
    """
    from torch.nn.attention import SDPBackend, sdpa_kernel
    from torch.profiler import ProfilerActivity, profile

    with torch.inference_mode(), sdpa_kernel([SDPBackend.MATH]), \
            profile(activities=[ProfilerActivity.CPU], with_flops=True, record_shapes=True) as prof:
        transfer(model, driving, target)
    return layer_matmul_flops(prof)


def measure_sizes(checkpoint: Path, inputs: Path, sizes, repeats: int) -> list[dict]:
    """One fresh process per size (see the module docstring)."""
    rows = []
    for size in sizes:
        cmd = [sys.executable, "-m", "lart_mini.bench.speed", str(checkpoint), str(inputs), str(size),
               str(repeats), str(torch.get_num_threads())]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise RuntimeError(f"speed probe at N2={size} failed:\n{done.stderr[-2000:]}")
        rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
    return rows


def _window_ms(model, driving, target, repeats: int, grad_mode=torch.inference_mode) -> float:
    """ms per frame of one forward pass over a (1, T, N1, 3) window."""
    sync = torch.cuda.synchronize if driving.is_cuda else None
    with grad_mode():
        model(driving, target)
        return _median_time(lambda: model(driving, target), repeats, sync) / driving.shape[1] * 1000


def settings(model, driving: torch.Tensor, target: torch.Tensor, repeats: int, try_compile: bool) -> list[dict]:
    """The same window timed under each setting; ms per frame, lower is better."""
    from torch.nn.attention import SDPBackend, sdpa_kernel

    rows = []
    default_threads = torch.get_num_threads()
    for n in sorted({1, default_threads}):
        torch.set_num_threads(n)
        rows.append({"setting": f"{n} thread{'s' if n > 1 else ''}, inference_mode",
                     "ms_per_frame": _window_ms(model, driving, target, repeats)})
    torch.set_num_threads(default_threads)
    rows.append({"setting": "no_grad instead of inference_mode",
                 "ms_per_frame": _window_ms(model, driving, target, repeats, torch.no_grad)})
    for backend in (SDPBackend.MATH, SDPBackend.FLASH_ATTENTION, SDPBackend.EFFICIENT_ATTENTION):
        try:
            with sdpa_kernel([backend]):
                ms = _window_ms(model, driving, target, repeats)
            rows.append({"setting": f"attention backend {backend.name}", "ms_per_frame": ms})
        except RuntimeError as err:  # not built for this device
            rows.append({"setting": f"attention backend {backend.name}", "ms_per_frame": None,
                         "note": str(err).splitlines()[0][:120]})
    if try_compile:
        start = time.perf_counter()
        compiled = torch.compile(model)
        with torch.inference_mode():
            compiled(driving, target)
        compile_s = time.perf_counter() - start
        rows.append({"setting": "torch.compile (default mode)", "ms_per_frame": _window_ms(compiled, driving, target, repeats),
                     "note": f"compilation took {compile_s:.0f} s"})
    return rows


def dominant_layers(model, driving: torch.Tensor, target: torch.Tensor) -> dict:
    """Where `transfer`'s time goes, and the achieved GFLOP/s of its matrix multiplies, from torch.profiler."""
    from torch.profiler import ProfilerActivity, profile

    with torch.inference_mode():
        transfer(model, driving, target)
        with profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
            transfer(model, driving, target)
    events = prof.key_averages()
    total_us = sum(e.self_cpu_time_total for e in events)
    mm = [e for e in events if e.key in MATMULS]
    mm_us = sum(e.self_cpu_time_total for e in mm)
    return {"matmul_gflop": sum(e.flops for e in mm) / 1e9, "matmul_time_share": mm_us / total_us,
            "matmul_gflops": sum(e.flops for e in mm) / (mm_us / 1e6) / 1e9 if mm_us else None,
            "ops": {e.key: round(e.self_cpu_time_total / total_us, 3) for e in
                    sorted(events, key=lambda e: -e.self_cpu_time_total)[:6]}}


if __name__ == "__main__":  # the per-size probe: checkpoint inputs size repeats threads
    ckpt, data, size, repeats, threads = sys.argv[1:6]
    print(json.dumps(measure_size(ckpt, data, int(size), int(repeats), int(threads))))
