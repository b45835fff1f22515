"""The commands that use a model: `transfer` (and the rest driver it and `evaluate` pick), `demo`.

One function per command (args: its argparse Namespace), each returning the process exit
status; what they need is imported when they run, so `lart-mini --help` stays instant.
"""
from __future__ import annotations

from pathlib import Path

from lart_mini.meshes.validate import InputError


def rest_driver_for(choice: str, domain: str, via_rest: bool, shipped_model: bool, device=None):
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


def _read_driving(args):
    """The driving sequence (T, N1, 3), its faces and its body at rest (N1, 3) (None where not known):
    a file, a folder of frames, or a built-in motion (whose rest mesh is known)."""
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
        return (dom.pose(template, shape, motion, frame_times(args.frames)).astype(np.float32), template.faces,
                dom.shaped_rest(template, shape)[0].astype(np.float32))
    path = Path(args.driving)
    if path.is_dir():
        sequence = load_sequence(path, args.up)
        return sequence.vertices, sequence.faces, None
    if path.suffix.lower() == ".glb":
        from lart_mini.meshes.export import read_glb_frames

        frames = read_glb_frames(path)
        return frames, load_mesh(path).faces, None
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
    driving, driving_faces, driving_rest = _read_driving(args)
    if args.driving_rest:
        if args.motion:
            raise InputError("--driving-rest is for your own --driving frames: a built-in --motion knows its body at rest")
        driving_rest = load_mesh(args.driving_rest, args.up).vertices
        if driving_rest.shape != driving.shape[1:]:
            raise InputError(f"--driving-rest must have the driving frames' {driving.shape[1]} vertices, in their "
                             f"order; {args.driving_rest} has {len(driving_rest)}")
    elif args.driving_turns and driving_rest is None:
        raise InputError("--driving-turns needs the driving body at rest: pass --driving-rest MESH (the driving "
                         "frames' vertices at rest, in their order)")
    turns = args.driving_turns or bool(args.driving_rest)
    target = load_mesh(args.target, args.up)
    from data_gen import domain

    model, _ = load_model(args.checkpoint or pretrained_for(args.domain))
    via_rest = args.via_rest or turns  # a posed target is turned from its estimate at rest
    frames = transfer(model, driving, target.vertices, scale=domain(args.domain).scale, mirror=args.mirror,
                      self_correct=args.self_correct, via_rest=via_rest, rigid=args.rigid,
                      target_faces=target.faces, rest=rest_body(args.domain) if via_rest else None,
                      rest_driver=rest_driver_for(args.rest_driver, args.domain, via_rest,
                                               args.checkpoint is None)[0],
                      drive_correct=args.drive_correct, driving_faces=driving_faces, twist=args.twist,
                      driving_rest=driving_rest if turns else None).numpy()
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
