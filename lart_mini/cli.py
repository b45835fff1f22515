"""The `lart-mini` command: generate data, demo (more subcommands join as they land).

Errors a user can cause are printed as one line and exit with status 2, no traceback.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path


def _generate(args) -> int:
    from tqdm import tqdm

    from data_gen.dataset import TripletConfig, make_triplet, save_triplet

    config = TripletConfig(
        split=args.split, frames=args.frames, frame_step=args.frame_step,
        driving_resolution=args.driving_resolution, target_resolution=args.target_resolution,
        shuffle=not args.no_shuffle, noise=args.noise, length=args.count, seed=args.seed,
    )
    out = Path(args.out)
    existing = sorted(out.glob("*.npz")) if out.exists() else []
    if existing and not args.force:
        raise FileExistsError(f"{out} already holds {len(existing)} samples; pass --force to overwrite them")
    out.mkdir(parents=True, exist_ok=True)
    for i in tqdm(range(config.num_samples), desc=f"generate {config.split}", unit="sample"):
        save_triplet(out / f"sample-{i:07d}.npz", make_triplet(config, i))
    (out / "config.json").write_text(json.dumps(asdict(config), indent=2))
    print(f"wrote {config.num_samples} {config.split} samples to {out}")
    return 0


def _bench_data(args) -> int:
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


def _demo(args) -> int:
    import numpy as np

    from data_gen import FAMILIES, Motion, humanoid, pose, render_grid, sample_shape

    template = humanoid("small")
    rng = np.random.default_rng(args.seed)
    shapes = [sample_shape(rng) for _ in range(3)]
    families = list(FAMILIES)[:: max(1, len(FAMILIES) // 4)][:4]
    rows, titles = [], []
    for shape in shapes:
        row = []
        for fam in families:
            motion = Motion(fam, {"amp": 1.0, "freq": FAMILIES[fam].__defaults__[1], "phase": 1.2, "side": 1})
            row.append(pose(template, shape, motion, [0.4])[0])
        rows.append(row)
        titles.append([f"{fam}, {shape.height:.2f} m" for fam in families])
    out = Path(args.out)
    stem, n = out, 1
    while out.exists():  # never overwrite a file that is already there
        out = stem.with_name(f"{stem.stem}-{n}{stem.suffix}")
        n += 1
    render_grid(rows, template.faces, out, titles=titles)
    print(f"wrote {out}: 3 sampled body shapes x 4 motion families")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lart-mini", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    g = sub.add_parser("generate", help="write a split of supervised triplets to disk (.npz)")
    g.add_argument("--split", default="train", choices=["train", "seen", "unseen"])
    g.add_argument("--count", type=int, default=64, help="number of samples")
    g.add_argument("--out", required=True, help="output folder")
    g.add_argument("--frames", type=int, default=3)
    g.add_argument("--frame-step", type=int, default=1)
    g.add_argument("--driving-resolution", default="small", choices=["small", "smpl", "detailed"])
    g.add_argument("--target-resolution", default="small", choices=["small", "smpl", "detailed"])
    g.add_argument("--noise", type=float, default=0.0, help="driving noise sd, metres")
    g.add_argument("--no-shuffle", action="store_true", help="keep template vertex order")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--force", action="store_true", help="overwrite samples already in --out")
    g.set_defaults(func=_generate)

    b = sub.add_parser("bench-data", help="measure triplet generation speed (samples per second)")
    b.add_argument("--count", type=int, default=50)
    b.set_defaults(func=_bench_data)

    d = sub.add_parser("demo", help="render sampled bodies doing several motions to a PNG")
    d.add_argument("--out", default="lart_mini_demo.png")
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileExistsError, FileNotFoundError, IndexError, KeyError) as err:
        print(f"lart-mini {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
