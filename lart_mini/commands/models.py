"""The commands that make and ship models: `generate`, `train`, `evaluate`, `release`, `ship`.

One function per command (args: its argparse Namespace), each returning the process exit
status; what they need is imported when they run, so `lart-mini --help` stays instant.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from lart_mini.meshes.validate import InputError

from .use import rest_driver_for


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
    from lart_mini.pipeline.evaluation import evaluate
    from lart_mini.pipeline.release import release_evaluation, report
    from lart_mini.pipeline.inference import CHECKPOINTS, PRETRAINED
    from lart_mini.pipeline.run_config import pick_device

    path = args.checkpoint or str(CHECKPOINTS / PRETRAINED)
    args.via_rest = args.via_rest or args.driving_turns  # a posed target is turned from its estimate at rest
    model, payload = load_model(path, map_location=pick_device(args.device))
    body = domain_of(payload)
    driver, driver_name = rest_driver_for(args.rest_driver, body, args.via_rest, args.checkpoint is None,
                                       next(model.parameters()).device)
    if args.full:
        result = release_evaluation(model, body, samples=args.samples, body_samples=args.body_samples,
                                    smpl_samples=args.body_samples, mirror=args.mirror,
                                    self_correct=args.self_correct, via_rest=args.via_rest, rigid=args.rigid,
                                    rest_driver=driver, drive_correct=args.drive_correct, twist=args.twist,
                                    driving_turns=args.driving_turns)
    else:
        result = {"results": [evaluate(model, split, samples=args.samples, resolution=args.resolution, domain=body,
                                       mirror=args.mirror, self_correct=args.self_correct, via_rest=args.via_rest,
                                       rigid=args.rigid, rest_driver=driver, drive_correct=args.drive_correct,
                                       twist=args.twist, driving_turns=args.driving_turns)
                              for split in args.splits]}
    how = [word for word, on in (("mirror-averaged", args.mirror), ("self-corrected", args.self_correct),
                                 ("via the target at rest", args.via_rest), ("rigidly refined", args.rigid),
                                 ("fed the driving-corrected motion", args.drive_correct),
                                 ("re-made by the driving body's turns", args.driving_turns),
                                 ("limbs turned further about their axes", args.twist)) if on]
    if driver is not None:
        how.append(f"answered by the rest driver {driver_name}")
    print(f"checkpoint {path} (step {payload['step']}){''.join(', ' + word for word in how)}")
    print(report(result))
    if args.json:
        Path(args.json).write_text(json.dumps({"checkpoint": str(path), "step": payload["step"],
                                               "mirror": args.mirror, "self_correct": args.self_correct,
                                               "via_rest": args.via_rest, "rigid": args.rigid,
                                               "rest_driver": driver_name, "drive_correct": args.drive_correct,
                                               "twist": args.twist, "driving_turns": args.driving_turns,
                                               **result}, indent=2))
    return 0


def release(args) -> int:
    """Ship a finished run: weights-only checkpoint, its log and its evaluation, in the package."""
    import json
    import shutil

    from lart_mini.pipeline.checkpoint import domain_of, save_checkpoint
    from lart_mini.pipeline.release import release_evaluation, report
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
