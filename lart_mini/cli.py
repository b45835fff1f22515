"""The `lart-mini` command line: its parser, and one line for what a user got wrong (the work is in `lart_mini.commands`).

Errors a user can cause (an `InputError`, a bad checkpoint, a missing or existing file) are
printed as one line and exit with status 2, no traceback; anything else is a bug and shows
its traceback.
"""
from __future__ import annotations

import argparse
import sys

from lart_mini import commands
from lart_mini.meshes.validate import InputError
from lart_mini.pipeline.checkpoint import CheckpointError


REST_DRIVER_HELP = ("with --via-rest, the model that answers onto the target and its estimate at rest: auto (with "
                    "the shipped model, the domain's shipped rest driver where it has one, the human's "
                    "rest_driver_small; else the model itself), self (the model itself), or a checkpoint")
DRIVE_CORRECT_HELP = ("first transfer the driving motion onto the driving body itself (with the other options) and feed "
                      "the model the motion plus a quarter of that answer's error, exaggerated where the model falls short: "
                      "less error, twice the time")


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
    g.set_defaults(func=commands.generate)

    t = sub.add_parser("train", help="train a model from a run config (JSON)")
    t.add_argument("--config", required=True, help="a JSON file, or a name from lart_mini/configs/")
    t.add_argument("--out", required=True, help="run folder: last.pt and log.jsonl")
    t.add_argument("--resume", action="store_true", help="continue the run in --out exactly")
    t.add_argument("--steps", type=int, default=None, help="override the config's step count")
    t.add_argument("--device", default=None, help="auto (default), cpu or cuda")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    t.add_argument("--data-workers", type=int, default=0,
                   help="processes making the batches ahead of the model (0: none); same batches, same weights")
    t.set_defaults(func=commands.train)

    e = sub.add_parser("evaluate", help="PMD x 1e-4 on the seen and unseen splits vs the no-motion baseline")
    e.add_argument("--checkpoint", default=None, help="default: the shipped checkpoint")
    e.add_argument("--splits", nargs="+", default=["seen", "unseen"], choices=["train", "seen", "unseen"])
    e.add_argument("--samples", type=int, default=128)
    e.add_argument("--resolution", default="small", choices=["small", "smpl", "detailed"])
    e.add_argument("--device", default="auto")
    e.add_argument("--json", default=None, help="also write the results to this JSON file")
    e.add_argument("--full", action="store_true",
                   help="the release evaluation: per family, the 6,890-vertex target, bodies not the template's own")
    e.add_argument("--body-samples", type=int, default=32, help="samples per body variant (with --full)")
    e.add_argument("--mirror", action="store_true",
                   help="score the mirror average: the model and its left-right mirror image, averaged (twice the time)")
    e.add_argument("--self-correct", action="store_true",
                   help="score the model with part of its error on the target driven by itself taken off (one more window)")
    e.add_argument("--via-rest", action="store_true",
                   help="score the answer blended with the transfer onto the target brought to rest by the model first")
    e.add_argument("--rigid", action="store_true",
                   help="score the answer refined as rigidly as possible towards the target's own surface")
    e.add_argument("--rest-driver", default="auto", help=REST_DRIVER_HELP)
    e.add_argument("--drive-correct", action="store_true", help=DRIVE_CORRECT_HELP)
    e.add_argument("--twist", action="store_true",
                   help="score the answer with every limb-like piece turned further about its own axis (last)")
    e.add_argument("--driving-turns", action="store_true",
                   help="score the answer re-made of the target's patches turned as the driving body's turn from "
                        "its rest mesh (data_gen's; last; implies --via-rest)")
    e.set_defaults(func=commands.evaluate)

    r = sub.add_parser("release", help="ship a finished run in lart_mini/checkpoints/ with its log and evaluation")
    r.add_argument("run", help="run folder holding last.pt and log.jsonl")
    r.add_argument("name", help="file stem, e.g. lart_small")
    r.add_argument("--samples", type=int, default=128)
    r.add_argument("--body-samples", type=int, default=32,
                   help="samples per body variant and for the 6,890-vertex target (human)")
    r.add_argument("--init-mix", type=float, default=None, metavar="W",
                   help="ship (1 - W) x the run's weights + W x its init_from's (default: the run config's init_mix)")
    r.add_argument("--force", action="store_true")
    r.set_defaults(func=commands.release)

    sh = sub.add_parser("ship", help="make a released candidate the shipped checkpoint; keep the old one as its next _vN")
    sh.add_argument("candidate", help="stem of a release in lart_mini/checkpoints/, e.g. lart_small_next")
    sh.add_argument("name", help="the shipped stem it replaces, e.g. lart_small")
    sh.add_argument("--config", required=True, help="the run config JSON the candidate was trained with")
    sh.add_argument("--comment", required=True, help="the new config's comment: how it was made, why it ships")
    sh.set_defaults(func=commands.ship)

    b = sub.add_parser("bench-data", help="measure triplet generation speed (samples per second)")
    b.add_argument("--count", type=int, default=50)
    b.set_defaults(func=commands.bench_data)
    bt = sub.add_parser("bench-train", help="measure training speed (samples per second), data and model apart")
    bt.add_argument("--steps", type=int, default=6, help="timed steps per setting (after 2 warm-up steps)")
    bt.add_argument("--threads", type=int, default=2)
    bt.add_argument("--decode-vertices", type=int, nargs="+", default=[0, 400],
                    help="TrainConfig.decode_vertices settings to compare (0: every vertex)")
    bt.set_defaults(func=commands.bench_train)

    bs = sub.add_parser("bench-speed", help="transfer ms per frame at 6,890-100,000 vertices vs an NPT-size peer")
    bs.add_argument("--out", default="benchmarks/speed", help="where bench-speed.md / .json go")
    bs.add_argument("--sizes", type=int, nargs="+", default=[6890, 28000, 100000], help="target vertex counts N2")
    bs.add_argument("--frames", type=int, default=9, help="driving frames of the timed sequence")
    bs.add_argument("--repeats", type=int, default=2, help="timed runs per size after a warm-up (the median)")
    bs.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    bs.add_argument("--force", action="store_true", help="replace an existing bench-speed.json")
    bs.set_defaults(func=commands.bench_speed)

    tr = sub.add_parser("transfer", help="move your own mesh with a driving sequence; write GLB, GIF or OBJs")
    tr.add_argument("--driving", default=None, help="a folder of frames (OBJ/PLY/GLB/OFF/STL) or an animated .glb")
    tr.add_argument("--motion", default=None, help="or a built-in motion family, e.g. walk, kick")
    tr.add_argument("--frames", type=int, default=60, help="frames of the built-in motion (30 fps)")
    tr.add_argument("--domain", default="human", choices=["human", "quadruped", "hand"],
                    help="the kind of body: picks the built-in motions, the default checkpoint and the size range")
    tr.add_argument("--target", required=True, help="your mesh: OBJ, PLY, GLB/glTF, OFF or STL")
    tr.add_argument("--up", default="auto", choices=["auto", "y", "z"],
                    help="the meshes' up axis (the model works Y up, facing +Z); auto: Z if much taller along Z")
    tr.add_argument("--out", required=True, help="result.glb (animated), result.gif, or a folder for frame_*.obj")
    tr.add_argument("--checkpoint", default=None, help="default: the shipped lart_small")
    tr.add_argument("--fps", type=float, default=30.0)
    tr.add_argument("--mirror", action="store_true",
                    help="also transfer the mirror images and average: less error, twice the time (human, quadruped)")
    tr.add_argument("--self-correct", action="store_true",
                    help="also transfer the target onto itself and take part of that error off: less error, one more window")
    tr.add_argument("--via-rest", action="store_true",
                    help="for a posed target, bring it to rest with the model first and blend in the transfer onto "
                         "that (the human's rest driver answering, see --rest-driver): less error, about two and a "
                         "half times the time (three without the driver)")
    tr.add_argument("--rigid", action="store_true",
                    help="refine every frame as rigidly as possible towards the target's own surface: smoother skin, less error")
    tr.add_argument("--rest-driver", default="auto", help=REST_DRIVER_HELP)
    tr.add_argument("--drive-correct", action="store_true", help=DRIVE_CORRECT_HELP)
    tr.add_argument("--twist", action="store_true",
                    help="last, turn every limb-like piece of the answer further about its own axis (the model "
                         "under-twists limbs): slightly truer face normals")
    tr.add_argument("--driving-turns", action="store_true",
                    help="last, re-make every frame of the target's own patches turned as the driving body's turn "
                         "from its rest mesh (known for --motion; give --driving-rest for your own frames): the limbs "
                         "turned the driving body's way, much truer face normals (implies --via-rest)")
    tr.add_argument("--driving-rest", default=None,
                    help="the driving body at rest in the domain's rest pose (the human's: standing, arms 45 degrees "
                         "down), a mesh with the driving frames' vertices in their order (implies --driving-turns)")
    tr.add_argument("--force", action="store_true", help="replace an existing output")
    tr.set_defaults(func=commands.transfer)

    bn = sub.add_parser("bench", help="quality, interpolation, denoising and speed tables in one run")
    bn.add_argument("--budget", default="quick", choices=["smoke", "quick", "full"],
                    help="smoke: CI check of every path; quick: minutes; full: the committed figures")
    bn.add_argument("--out", default=None, help="where bench.md / bench.json go (default benchmarks/BUDGET)")
    bn.add_argument("--work", default=None, help="training runs, resumed on a rerun (default runs/bench-BUDGET)")
    bn.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    bn.add_argument("--force", action="store_true", help="replace an existing bench.md / bench.json")
    bn.add_argument("--quiet", action="store_true", help="no progress bars")
    bn.set_defaults(func=commands.bench)

    d = sub.add_parser("demo", help="render sampled bodies doing several motions to a PNG")
    d.add_argument("--out", default="lart_mini_demo.png")
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(func=commands.demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    import warnings

    args = build_parser().parse_args(argv)

    def one_line(message, category, filename, lineno, file=None, line=None):  # no source line, no path
        print(f"lart-mini {args.command}: warning: {message}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = one_line
        try:
            return args.func(args)
        except (InputError, CheckpointError, FileExistsError, FileNotFoundError) as err:
            print(f"lart-mini {args.command}: error: {err}", file=sys.stderr)
            return 2


if __name__ == "__main__":
    sys.exit(main())
