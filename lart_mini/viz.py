"""3-D viewers for the notebooks (pythreejs + ipywidgets), each with a matplotlib still beside it.

A live kernel drives the widgets (a Play button and a slider step through frames); a reader
without one (GitHub, a docs site) sees the matplotlib still, since pythreejs widget state
cannot be embedded in a static page.

Dimensions: T frames, N vertices, F faces.
"""
from __future__ import annotations

import numpy as np

from data_gen.render import draw_mesh

#: Colours of the three roles, shared by widgets and stills.
COLOURS = {"driving": "#e39b5b", "target": "#8fb3e6", "output": "#7cc79a"}


def _float32(a) -> np.ndarray:
    # Plain float32 arrays: trimesh's TrackedArray or float64 trip traittypes warnings.
    return np.ascontiguousarray(np.asarray(a, dtype=np.float32))


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (N, 3), unit length (a mesh without normals renders dark)."""
    import trimesh

    return _float32(trimesh.Trimesh(np.asarray(vertices, dtype=np.float64), faces, process=False).vertex_normals)


def mesh_object(vertices, faces, colour="#8fb3e6", vertex_colours=None, offset=(0.0, 0.0, 0.0)):
    """A pythreejs Mesh for (N, 3) vertices and (F, 3) faces, optionally coloured per vertex."""
    import pythreejs as p3

    attrs = {
        "position": p3.BufferAttribute(array=_float32(vertices)),
        "normal": p3.BufferAttribute(array=vertex_normals(vertices, faces)),
        "index": p3.BufferAttribute(array=np.ascontiguousarray(np.asarray(faces, dtype=np.uint32).ravel())),
    }
    if vertex_colours is not None:
        attrs["color"] = p3.BufferAttribute(array=_float32(vertex_colours))
    material = p3.MeshStandardMaterial(
        color="white" if vertex_colours is not None else colour, roughness=0.75, metalness=0.0,
        vertexColors="VertexColors" if vertex_colours is not None else "NoColors", side="DoubleSide")
    return p3.Mesh(geometry=p3.BufferGeometry(attributes=attrs), material=material, position=list(offset))


def _lights():
    import pythreejs as p3

    # An explicit shadow camera on the light keeps pythreejs' front end from logging
    # "t.on is not a function" for the default one (WIDGETS.md).
    shadow = p3.DirectionalLightShadow(camera=p3.OrthographicCamera(-2, 2, 2, -2, 0.1, 20))
    key = p3.DirectionalLight(color="white", intensity=0.7, position=[2.0, 3.0, 4.0], shadow=shadow)
    return [key, p3.AmbientLight(color="white", intensity=0.45)]


def scene_view(objects, width=640, height=420, distance=3.2):
    """A Renderer with orbit controls around the given pythreejs objects."""
    import pythreejs as p3

    camera = p3.PerspectiveCamera(position=[0.0, 0.2, distance], fov=40, aspect=width / height,
                                  children=_lights()[:1])
    scene = p3.Scene(children=[*objects, camera, _lights()[1]], background="#f4f4f4")
    return p3.Renderer(camera=camera, scene=scene, controls=[p3.OrbitControls(controlling=camera)],
                       width=width, height=height, antialias=True)


def _spacing(meshes) -> float:
    return max(float(np.ptp(np.asarray(m)[..., 0])) for m in meshes) + 0.25


def sequence_player(sequences, faces, titles=None, colours=None, fps=15, width=720, height=420):
    """Side-by-side animated meshes with a Play button and a frame slider.

    Args:
        sequences: list of float arrays, each (T, N_i, 3) metres (same T), e.g. driving,
            target repeated, output.
        faces: list of int arrays (F_i, 3), one per sequence.
        titles, colours: optional labels and hex colours per sequence.

    Returns:
        An ipywidgets VBox: the renderer, then Play + slider. `.frame_slider` is the slider.
    """
    import ipywidgets as w

    sequences = [np.asarray(s) for s in sequences]
    t = sequences[0].shape[0]
    if any(s.shape[0] != t for s in sequences):
        raise ValueError(f"every sequence needs the same number of frames, got {[s.shape[0] for s in sequences]}")
    colours = colours or [list(COLOURS.values())[i % 3] for i in range(len(sequences))]
    step = _spacing([s[0] for s in sequences])
    x0 = -step * (len(sequences) - 1) / 2
    objs = [mesh_object(s[0], f, c, offset=(x0 + i * step, 0, 0))
            for i, (s, f, c) in enumerate(zip(sequences, faces, colours))]
    view = scene_view(objs, width, height, distance=1.6 + 1.2 * len(sequences))
    play = w.Play(min=0, max=t - 1, step=1, interval=int(1000 / fps), description="play")
    slider = w.IntSlider(min=0, max=t - 1, description="frame")
    w.jslink((play, "value"), (slider, "value"))

    def show(change):
        k = change["new"]
        for obj, seq, f in zip(objs, sequences, faces):
            obj.geometry.attributes["position"].array = _float32(seq[k])
            obj.geometry.attributes["normal"].array = vertex_normals(seq[k], f)

    slider.observe(show, names="value")
    label = w.HTML(" | ".join(f"<b style='color:{c}'>{n}</b>" for n, c in zip(titles or [], colours)))
    box = w.VBox([label, view, w.HBox([play, slider])])
    box.frame_slider = slider
    return box


def still(meshes, faces, titles=None, colours=None, path=None, azimuth=20.0, size=2.2):
    """A matplotlib still of meshes side by side (the offline twin of a 3-D widget).

    Args:
        meshes: list of float arrays (N_i, 3), metres.
        faces: list of int arrays (F_i, 3).
        path: optional PNG path.

    Returns:
        The matplotlib Figure.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb

    colours = colours or [list(COLOURS.values())[i % 3] for i in range(len(meshes))]
    fig, ax = plt.subplots(figsize=(size * len(meshes), size * 1.25))
    step = _spacing(meshes)
    for i, (m, f, c) in enumerate(zip(meshes, faces, colours)):
        m = np.asarray(m)
        centred = m - (m.max(0) + m.min(0)) / 2
        draw_mesh(ax, centred, f, colour=to_rgb(c), azimuth=azimuth, offset=(i * step, 0.0))
        if titles:
            ax.text(i * step, 1.0, titles[i], ha="center", fontsize=9)
    ax.set_xlim(-step / 2, step * (len(meshes) - 0.5))
    ax.set_ylim(-1.0, 1.1)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if path is not None:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def correspondence_colours(driving: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Colours that show a soft correspondence: driving colours carried to the target.

    Each driving vertex gets a colour from its position (x, y, z -> r, g, b over the
    bounding box); each target vertex gets the attention-weighted mix of them.

    Args:
        driving: (N1, 3) metres. weights: (N2, N1) rows summing to 1 (model.correspondence).

    Returns:
        (driving colours (N1, 3), target colours (N2, 3)), RGB in [0, 1].
    """
    lo, hi = driving.min(0), driving.max(0)
    src = (driving - lo) / np.maximum(hi - lo, 1e-9)
    return src, np.clip(np.asarray(weights) @ src, 0.0, 1.0)
