"""What each `lart-mini` command does, one function per command (args: its argparse Namespace).

`lart_mini.cli` parses the command line and turns the errors a user can cause into one
line; these functions do the work, importing what they need when they run, so `lart-mini
--help` stays instant. Each returns the process exit status.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from lart_mini.meshes.validate import InputError


def _rest_driver(choice: str, domain: str, via_rest: bool, shipped_model: bool, device=None):
    """(the model `--rest-driver` names for `--via-rest`, its name); (None, None): the model answers itself.

    auto: the domain's shipped rest driver (`via_rest.REST_DRIVER` for the human, a fine-tune of
    lart_small) where there is one, with the shipped model only (`shipped_model`: no --checkpoint
    given), so a checkpoint of your own is scored on its own answers; self: none; anything
    else: a checkpoint path or a shipped checkpoint's name.
    """
    from lart_mini.pipeline.checkpoint import CHECKPOINTS, checkpoint_path, load_model
    from lart_mini.pipeline.via_rest import REST_DRIVER

    if not via_rest or choice == "self":
        return None, None
    if choice == "auto":
        path, choice = CHECKPOINTS / f"{REST_DRIVER}.pt", REST_DRIVER
        if domain != "human" or not shipped_model or not path.is_file():
            return None, None
    else:
        path = checkpoint_path(choice)
    return load_model(path, map_location=device)[0], choice


def generate(args) -> int:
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


def train(args) -> int:
    from dataclasses import replace

    from lart_mini.pipeline.run_config import load_run_config, resolve_config
    from lart_mini.pipeline.training import train

    import torch

    if args.threads:
        torch.set_num_threads(args.threads)
    path = resolve_config(args.config)
    try:
        model_config, train_config = load_run_config(path)
    except (ValueError, TypeError, KeyError) as err:  # a config file the user wrote or edited
        raise InputError(f"{path}: {err}") from err
    if args.steps is not None:
        if args.steps < 1:
            raise InputError(f"--steps must be >= 1, got {args.steps}")
        stop_at = train_config.stop_at
        if stop_at is not None and stop_at > args.steps:
            # stop_at marks where a planned run was cut short; a shorter --steps run ends before it
            print(f"{path.name}: its stop_at {stop_at} is past --steps {args.steps}; running all {args.steps} steps")
            stop_at = None
        train_config = replace(train_config, steps=args.steps, stop_at=stop_at)
    if args.device is not None:
        train_config = replace(train_config, device=args.device)
    if args.data_workers < 0:
        raise InputError(f"--data-workers must be >= 0, got {args.data_workers}")
    ckpt = train(model_config, train_config, args.out, resume=args.resume, progress=not args.quiet,
                 data_workers=args.data_workers)
    print(f"wrote {ckpt}")
    return 0


def evaluate(args) -> int:
    import json

    from lart_mini.pipeline.checkpoint import domain_of, load_model
    from lart_mini.pipeline.evaluation import evaluate, release_evaluation, report
    from lart_mini.pipeline.inference import CHECKPOINTS, PRETRAINED
    from lart_mini.pipeline.run_config import pick_device

    path = args.checkpoint or str(CHECKPOINTS / PRETRAINED)
    model, payload = load_model(path, map_location=pick_device(args.device))
    body = domain_of(payload)
    driver, driver_name = _rest_driver(args.rest_driver, body, args.via_rest, args.checkpoint is None,
                                       next(model.parameters()).device)
    if args.full:
        result = release_evaluation(model, body, samples=args.samples, body_samples=args.body_samples,
                                    smpl_samples=args.body_samples, mirror=args.mirror,
                                    self_correct=args.self_correct, via_rest=args.via_rest, rigid=args.rigid,
                                    rest_driver=driver, drive_correct=args.drive_correct)
    else:
        result = {"results": [evaluate(model, split, samples=args.samples, resolution=args.resolution, domain=body,
                                       mirror=args.mirror, self_correct=args.self_correct, via_rest=args.via_rest,
                                       rigid=args.rigid, rest_driver=driver, drive_correct=args.drive_correct)
                              for split in args.splits]}
    how = [word for word, on in (("mirror-averaged", args.mirror), ("self-corrected", args.self_correct),
                                 ("via the target at rest", args.via_rest), ("rigidly refined", args.rigid),
                                 ("fed the driving-corrected motion", args.drive_correct)) if on]
    if driver is not None:
        how.append(f"answered by the rest driver {driver_name}")
    print(f"checkpoint {path} (step {payload['step']}){''.join(', ' + word for word in how)}")
    print(report(result))
    if args.json:
        Path(args.json).write_text(json.dumps({"checkpoint": str(path), "step": payload["step"],
                                               "mirror": args.mirror, "self_correct": args.self_correct,
                                               "via_rest": args.via_rest, "rigid": args.rigid,
                                               "rest_driver": driver_name, "drive_correct": args.drive_correct,
                                               **result}, indent=2))
    return 0


def release(args) -> int:
    """Ship a finished run: weights-only checkpoint, its log and its evaluation, in the package."""
    import json
    import shutil

    from lart_mini.pipeline.checkpoint import domain_of, save_checkpoint
    from lart_mini.pipeline.evaluation import release_evaluation, report
    from lart_mini.pipeline.inference import CHECKPOINTS
    from lart_mini.pipeline.run_config import jsonable
    from lart_mini.pipeline.weight_mix import released_model

    run = Path(args.run)
    dest = CHECKPOINTS
    out = dest / f"{args.name}.pt"
    if out.exists() and not args.force:
        raise FileExistsError(f"{out} exists; pass --force to replace it")
    model, payload, tc = released_model(run / "last.pt", args.init_mix)
    body = domain_of(payload)
    metrics = {"elapsed_s": payload["metrics"].get("elapsed_s"), "train_config": jsonable(tc),
               **release_evaluation(model, body, samples=args.samples, body_samples=args.body_samples,
                                    smpl_samples=args.body_samples)}
    save_checkpoint(out, model, payload["step"], metrics)  # no optimiser state: a third of the size
    shutil.copyfile(run / "log.jsonl", dest / f"{args.name}.log.jsonl")
    (dest / f"{args.name}.eval.json").write_text(json.dumps(metrics, indent=2))
    (dest / f"{args.name}.eval.md").write_text(report(metrics) + "\n")
    hours = (metrics["elapsed_s"] or 0) / 3600
    print(f"released {out} (step {payload['step']}, {hours:.2f} h of training)")
    print(report(metrics))
    return 0


def ship(args) -> int:
    """Make a released candidate the shipped checkpoint (lart_mini.pipeline.shipping.ship)."""
    from lart_mini.pipeline import run_config
    from lart_mini.pipeline.inference import CHECKPOINTS
    from lart_mini.pipeline.shipping import ship as ship_release

    retired = ship_release(args.candidate, args.name, args.config, args.comment, CHECKPOINTS, run_config.CONFIGS)
    kept = f"; the one it replaces is now {retired} (checkpoint, log, evaluation, config)" if retired else ""
    print(f"shipped {args.candidate} as {args.name}{kept}")
    return 0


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


def _read_driving(args):
    """The driving sequence (T, N1, 3) and its faces: a file, a folder of frames, or a built-in motion."""
    import numpy as np

    from lart_mini.meshes.meshio import load_mesh, load_sequence

    if args.motion:
        from data_gen import domain, frame_times

        dom = domain(args.domain)
        if args.motion not in dom.families:
            raise InputError(f"--motion must be one of {', '.join(sorted(dom.families))} for the {dom.name}, "
                             f"got {args.motion!r}")
        motion = dom.motion.typical(args.motion)
        template = dom.template("small")
        shape = dom.sample_shape(np.random.default_rng(0))  # a fixed body of the shape space
        return dom.pose(template, shape, motion, frame_times(args.frames)).astype(np.float32), template.faces
    path = Path(args.driving)
    if path.is_dir():
        sequence = load_sequence(path, args.up)
        return sequence.vertices, sequence.faces
    if path.suffix.lower() == ".glb":
        from lart_mini.meshes.export import read_glb_frames

        frames = read_glb_frames(path)
        return frames, load_mesh(path).faces
    raise InputError(f"--driving must be a folder of frames or an animated .glb (from lart-mini transfer), got {path}")


def transfer(args) -> int:
    import numpy as np

    from lart_mini.pipeline.checkpoint import load_model
    from lart_mini.meshes.export import export_glb, export_obj_sequence
    from lart_mini.pipeline.inference import pretrained_for, transfer
    from lart_mini.pipeline.mirror import check_symmetric
    from lart_mini.pipeline.via_rest import rest_body
    from lart_mini.meshes.meshio import from_y_up, load_mesh

    if bool(args.driving) == bool(args.motion):
        raise InputError("give exactly one of --driving (your frames) or --motion (a built-in motion)")
    out = Path(args.out)
    if out.suffix.lower() not in (".glb", ".gif", "") or (out.suffix == "" and out.is_file()):
        raise InputError(f"--out must end in .glb or .gif, or name a folder for an OBJ sequence, got {out}")
    if out.exists() and not args.force and (out.is_file() or any(out.glob("frame_*.obj"))):
        raise FileExistsError(f"{out} exists; pass --force to replace it")
    if args.mirror:
        check_symmetric(args.domain)
    driving, driving_faces = _read_driving(args)
    target = load_mesh(args.target, args.up)
    from data_gen import domain

    model, _ = load_model(args.checkpoint or pretrained_for(args.domain))
    frames = transfer(model, driving, target.vertices, scale=domain(args.domain).scale, mirror=args.mirror,
                      self_correct=args.self_correct, via_rest=args.via_rest, rigid=args.rigid,
                      target_faces=target.faces, rest=rest_body(args.domain) if args.via_rest else None,
                      rest_driver=_rest_driver(args.rest_driver, args.domain, args.via_rest,
                                               args.checkpoint is None)[0],
                      drive_correct=args.drive_correct, driving_faces=driving_faces).numpy()
    frames = frames + (target.vertices.max(0) + target.vertices.min(0)) / 2  # back where the target stood
    if out.suffix.lower() == ".glb":
        export_glb(frames, target.faces, out, fps=args.fps, force=args.force)
    elif out.suffix.lower() == ".gif":
        from lart_mini.meshes.export import export_gif

        export_gif(frames, target.faces, out, fps=args.fps, force=args.force)
    else:  # OBJ frames in the target file's own frame, so they line up with it in any tool
        export_obj_sequence(from_y_up(frames, target.up), target.faces, out, force=args.force)
    print(f"wrote {out}: {len(frames)} frames of {target.vertices.shape[0]} vertices ({np.ptp(frames[..., 1]):.2f} units tall)")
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


def demo(args) -> int:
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
            motion = Motion.typical(fam, phase=1.2)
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
