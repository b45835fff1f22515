"""The benchmark commands: `bench-data`, `bench-train`, `bench-speed`, `bench`.

One function per command (args: its argparse Namespace), each returning the process exit
status; what they need is imported when they run, so `lart-mini --help` stays instant.
"""
from __future__ import annotations

from pathlib import Path


def bench_data(args) -> int:
    import time

    from data_gen.dataset import TripletConfig, make_triplet

    print("| driving | target | samples/s (T=3, in memory, 1 process) |\n|---|---|---|")
    for drv, tgt in (("small", "small"), ("small", "smpl"), ("smpl", "smpl"), ("small", "detailed")):
        config = TripletConfig(driving_resolution=drv, target_resolution=tgt)
        make_triplet(config, 0)  # builds (or loads) the templates outside the timing
        start = time.perf_counter()
        for i in range(args.count):
            make_triplet(config, i)
        print(f"| {drv} | {tgt} | {args.count / (time.perf_counter() - start):.1f} |")
    return 0


def bench_train(args) -> int:
    import torch

    from lart_mini.bench.train_speed import measure, throughput_markdown

    torch.set_num_threads(args.threads)
    print(throughput_markdown(measure(tuple(args.decode_vertices), steps=args.steps)))
    return 0


def bench_speed(args) -> int:
    import torch

    from lart_mini.bench.transfer_speed import markdown, run

    if args.threads:
        torch.set_num_threads(args.threads)
    out = Path(args.out)
    if (out / "bench-speed.json").exists() and not args.force:
        raise FileExistsError(f"{out / 'bench-speed.json'} exists; pass --force to replace it")
    print(markdown(run(out, frames=args.frames, repeats=args.repeats, sizes=tuple(args.sizes))))
    return 0


def bench(args) -> int:
    import torch

    from lart_mini.bench.experiments import run_bench

    if args.threads:
        torch.set_num_threads(args.threads)
    out = Path(args.out or f"benchmarks/{args.budget}")
    work = Path(args.work or f"runs/bench-{args.budget}")
    result = run_bench(args.budget, out, work, progress=not args.quiet, force=args.force)
    from lart_mini.bench.experiments import markdown

    print(markdown(result))
    print(f"wrote {out / 'bench.md'} and {out / 'bench.json'}")
    return 0
