"""Writing results: an OBJ per frame, an animated GLB (morph targets), a GIF.

Every file is written atomically (a temporary file renamed into place, data_gen.atomic),
and an existing file is never replaced unless ``force=True``.

The GLB holds frame 0 as the mesh and every frame as a morph target (its offset from
frame 0), with an animation that moves the target weights one frame at a time at `fps`:
Blender imports it as shape keys with an action, three.js's GLTFLoader plays it with an
AnimationMixer. glTF 2.0 has no per-frame meshes, which is why morph targets; trimesh
reads the base mesh (and the frame count from the scene's extras), `read_glb_frames` the
frames. No library in our dependencies writes morph-target animation, so the small
writer is here.

Dimensions: T frames, N vertices, F faces.
"""
from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

from data_gen.atomic import atomic_open

from .validate import InputError, check_faces, check_points

_FLOAT, _UINT = 5126, 5125          # glTF component types
_ARRAY, _ELEMENTS = 34962, 34963    # buffer view targets


def _frames_and_faces(frames, faces) -> tuple[np.ndarray, np.ndarray]:
    frames = check_points(frames, "frames", dims=(3,), min_vertices=3).numpy()
    return frames, check_faces(faces, frames.shape[1])


def _refuse_existing(paths: list[Path], force: bool) -> None:
    existing = [p for p in paths if p.exists()]
    if existing and not force:
        raise FileExistsError(f"{existing[0]} exists{f' (and {len(existing) - 1} more)' if len(existing) > 1 else ''}; "
                              "pass force=True (--force) to replace")


def export_obj_sequence(frames, faces, folder: str | Path, force: bool = False) -> list[Path]:
    """frame_0000.obj, frame_0001.obj, ... in `folder`, one per frame.

    Args:
        frames: (T, N, 3) vertices. faces: (F, 3) triangles.
        force: replace existing frame files (and remove frame files beyond T, so the
            folder holds exactly this sequence).

    Returns:
        The paths written.
    """
    import trimesh

    frames, faces = _frames_and_faces(frames, faces)
    folder = Path(folder)
    paths = [folder / f"frame_{i:04d}.obj" for i in range(len(frames))]
    stale = sorted(set(folder.glob("frame_*.obj")) - set(paths)) if folder.is_dir() else []
    _refuse_existing(paths + stale, force)
    for path, verts in zip(paths, frames):
        text = trimesh.Trimesh(verts, faces, process=False).export(file_type="obj")
        with atomic_open(path) as fh:
            fh.write(text.encode())
    for path in stale:
        path.unlink()
    return paths


def _pad4(b: bytes, fill: bytes = b"\0") -> bytes:
    return b + fill * (-len(b) % 4)


def export_glb(frames, faces, path: str | Path, fps: float = 30.0, force: bool = False) -> Path:
    """An animated binary glTF: frame 0 as the mesh, frames as morph targets, an animation at fps.

    Args:
        frames: (T, N, 3) vertices, metres. faces: (F, 3) triangles.
    """
    import trimesh

    frames, faces = _frames_and_faces(frames, faces)
    if not fps > 0:
        raise InputError(f"fps must be positive, got {fps}")
    path = Path(path)
    _refuse_existing([path], force)
    T, N, _ = frames.shape
    base = frames[0].astype(np.float32)
    normals = trimesh.Trimesh(base, faces, process=False).vertex_normals.astype(np.float32)
    times = (np.arange(T) / fps).astype(np.float32)
    weights = np.eye(T, dtype=np.float32)  # at time k, target k has weight 1: the mesh is frame k
    blobs, views, accessors = [], [], []

    def add(array: np.ndarray, kind: str, target: int | None = None, bounds: bool = False) -> int:
        data = array.tobytes()
        offset = sum(len(b) for b in blobs)
        blobs.append(_pad4(data))
        view = {"buffer": 0, "byteOffset": offset, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        views.append(view)
        acc = {"bufferView": len(views) - 1, "componentType": _UINT if array.dtype == np.uint32 else _FLOAT,
               "count": int(array.shape[0]), "type": kind}
        if bounds:  # required for POSITION and animation inputs
            acc["min"] = np.atleast_1d(array.min(axis=0)).astype(float).tolist()
            acc["max"] = np.atleast_1d(array.max(axis=0)).astype(float).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    position = add(base, "VEC3", _ARRAY, bounds=True)
    normal = add(normals, "VEC3", _ARRAY)
    indices = add(faces.astype(np.uint32).reshape(-1), "SCALAR", _ELEMENTS)
    targets = [{"POSITION": add((f - base).astype(np.float32), "VEC3", _ARRAY, bounds=True)} for f in frames]
    t_in = add(times, "SCALAR", bounds=True)
    w_out = add(weights.reshape(-1), "SCALAR")
    gltf = {
        "asset": {"version": "2.0", "generator": "lart_mini"},
        "scene": 0,
        "scenes": [{"nodes": [0], "extras": {"frames": T, "fps": fps}}],
        "nodes": [{"mesh": 0, "name": "lart_mini"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position, "NORMAL": normal},
                                    "indices": indices, "targets": targets}],
                    "weights": weights[0].tolist(), "extras": {"targetNames": [f"frame_{i:04d}" for i in range(T)]}}],
        "animations": [{"name": "motion", "samplers": [{"input": t_in, "output": w_out, "interpolation": "LINEAR"}],
                        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}],
        "buffers": [{"byteLength": sum(len(b) for b in blobs)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    js = _pad4(json.dumps(gltf, separators=(",", ":")).encode(), b" ")
    binary = b"".join(blobs)
    with atomic_open(path) as fh:
        fh.write(struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(js) + 8 + len(binary)))
        fh.write(struct.pack("<I4s", len(js), b"JSON") + js)
        fh.write(struct.pack("<I4s", len(binary), b"BIN\0") + binary)
    return path


def read_glb_frames(path: str | Path) -> np.ndarray:
    """The (T, N, 3) frames of a GLB written by `export_glb` (base + each morph target)."""
    raw = Path(path).read_bytes()
    magic, version, _ = struct.unpack_from("<4sII", raw, 0)
    if magic != b"glTF" or version != 2:
        raise InputError(f"{path}: not a binary glTF 2.0 file")
    js_len, _ = struct.unpack_from("<I4s", raw, 12)
    gltf = json.loads(raw[20:20 + js_len])
    binary = raw[20 + js_len + 8:]

    def read(index: int) -> np.ndarray:
        acc = gltf["accessors"][index]
        view = gltf["bufferViews"][acc["bufferView"]]
        flat = np.frombuffer(binary, np.float32, count=acc["count"] * 3, offset=view["byteOffset"])
        return flat.reshape(-1, 3)

    prim = gltf["meshes"][0]["primitives"][0]
    base = read(prim["attributes"]["POSITION"])
    return np.stack([base + read(t["POSITION"]) for t in prim.get("targets", [])] or [base])


def export_gif(frames, faces, path: str | Path, fps: float = 15.0, force: bool = False,
               azimuth: float = 25.0, size: float = 3.0) -> Path:
    """An animated GIF drawn with matplotlib (flat shaded, fixed camera), one image per frame.

    Args:
        frames: (T, N, 3) vertices. faces: (F, 3). size: inches of the square image.
    """
    import matplotlib
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    from data_gen.render import draw_mesh, view_matrix

    frames, faces = _frames_and_faces(frames, faces)
    if not fps > 0:
        raise InputError(f"fps must be positive, got {fps}")
    path = Path(path)
    _refuse_existing([path], force)
    flat = frames.reshape(-1, 3) @ view_matrix(azimuth).T  # screen bounds over the whole motion
    lo, hi = flat.min(0), flat.max(0)
    half = 0.55 * float((hi - lo)[:2].max())
    mid = (lo + hi)[:2] / 2
    fig = Figure(figsize=(size, size), dpi=80)
    ax = fig.add_axes((0, 0, 1, 1))

    def draw(i):
        ax.clear()
        ax.set_axis_off()
        ax.set_aspect("equal")
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        draw_mesh(ax, frames[i], faces, azimuth=azimuth)

    anim = FuncAnimation(fig, draw, frames=len(frames))
    with matplotlib.rc_context({"savefig.facecolor": "white"}):
        tmp = path.with_name(path.name + ".writing.gif")  # PillowWriter wants a file name
        try:
            anim.save(tmp, writer=PillowWriter(fps=fps))
            with atomic_open(path) as fh:
                fh.write(tmp.read_bytes())
        finally:
            tmp.unlink(missing_ok=True)
    return path
