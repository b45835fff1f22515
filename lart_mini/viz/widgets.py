"""3-D viewers for the notebooks (pythreejs + ipywidgets); `stills` has a matplotlib still for each.

A live kernel drives the widgets (a Play button and a slider step through frames); a reader
without one (GitHub, a docs site) sees the matplotlib still, since pythreejs widget state
cannot be embedded in a static page (its static embed needs a CDN; pythreejs issue 409).

Every viewer centres each mesh on the bounding-box centre of its first frame, so bodies
posed with their feet on y = 0 (``data_gen.pose``) and centred dataset meshes both sit in
the middle of the view, while motion of the root (a jump, a squat) stays visible.

Dimensions: T frames, N vertices, F faces.
"""
from __future__ import annotations

import numpy as np

from .common import COLOURS, _bbox_centre, _check_mesh, _float32, _spacing, vertex_normals


def mesh_object(vertices, faces, colour="#8fb3e6", vertex_colours=None, offset=(0.0, 0.0, 0.0)):
    """A pythreejs Mesh for (N, 3) vertices and (F, 3) faces, optionally coloured per vertex.

    Args:
        vertices: float array of shape (N, 3), metres.
        faces: int array of shape (F, 3).
        colour: hex colour, used when `vertex_colours` is None.
        vertex_colours: optional float array of shape (N, 3), RGB in [0, 1].
        offset: the Mesh's position (x, y, z), metres.
    """
    import pythreejs as p3

    vertices, faces = _check_mesh(vertices, faces)
    attrs = {
        "position": p3.BufferAttribute(array=_float32(vertices)),
        "normal": p3.BufferAttribute(array=vertex_normals(vertices, faces)),
        "index": p3.BufferAttribute(array=np.ascontiguousarray(faces.astype(np.uint32).ravel())),
    }
    if vertex_colours is not None:
        vertex_colours = np.asarray(vertex_colours)
        if vertex_colours.shape != vertices.shape:
            raise ValueError(f"vertex_colours must have shape {vertices.shape}, got {vertex_colours.shape}")
        attrs["color"] = p3.BufferAttribute(array=_float32(vertex_colours))
    material = p3.MeshStandardMaterial(
        color="white" if vertex_colours is not None else colour, roughness=0.75, metalness=0.0,
        vertexColors="VertexColors" if vertex_colours is not None else "NoColors", side="DoubleSide")
    return p3.Mesh(geometry=p3.BufferGeometry(attributes=attrs), material=material,
                   position=[float(x) for x in offset])


def set_vertices(obj, vertices, faces) -> None:
    """Move the vertices of a Mesh from `mesh_object` (same N), normals recomputed.

    Assigning a new array to a BufferAttribute is what syncs it to the browser; editing
    the array in place sends nothing (pythreejs issue 255).
    """
    attrs = obj.geometry.attributes
    if np.shape(vertices) != attrs["position"].array.shape:
        raise ValueError(f"vertices must have shape {attrs['position'].array.shape}, got {np.shape(vertices)}")
    attrs["normal"].array = vertex_normals(vertices, faces)
    attrs["position"].array = _float32(vertices)


def _lights():
    import pythreejs as p3

    # An explicit shadow camera on the light keeps pythreejs' front end from logging
    # "t.on is not a function" for the default one (seen in headless Chromium).
    shadow = p3.DirectionalLightShadow(camera=p3.OrthographicCamera(-2, 2, 2, -2, 0.1, 20))
    key = p3.DirectionalLight(color="white", intensity=0.7, position=[2.0, 3.0, 4.0], shadow=shadow)
    return key, p3.AmbientLight(color="white", intensity=0.45)


def scene_view(objects, width=640, height=420, distance=3.2):
    """A Renderer with orbit controls around the origin, looking at the given pythreejs objects.

    The key light rides on the camera, so the lit side follows the viewer while orbiting.
    """
    import pythreejs as p3

    key, ambient = _lights()
    camera = p3.PerspectiveCamera(position=[0.0, 0.2, distance], fov=40, aspect=width / height,
                                  children=[key])
    scene = p3.Scene(children=[*objects, camera, ambient], background="#f4f4f4")
    return p3.Renderer(camera=camera, scene=scene, controls=[p3.OrbitControls(controlling=camera)],
                       width=width, height=height, antialias=True)


def _distance(num_meshes: int, width: int, height: int, spacing: float) -> float:
    # Far enough for a 2 m body (fov 40 deg) and for the whole row of meshes across.
    tan = np.tan(np.radians(20.0))
    return float(max(1.1 / tan, (spacing * num_meshes / 2 + 0.1) / (tan * width / height)) + 0.3)


def _label(titles, colours):
    import ipywidgets as w

    return w.HTML(" | ".join(f"<b style='color:{c}'>{n}</b>" for n, c in zip(titles or [], colours)))


def sequence_player(sequences, faces, titles=None, colours=None, fps=15, width=720, height=420,
                    label="frame", values=None):
    """Side-by-side animated meshes with a Play button and a frame slider.

    The "frames" can be any precomputed axis: time, an interpolation alpha (notebook 10)
    or a noise level (notebook 11); `label` names the slider and `values` (T,) shows the
    quantity each step stands for.

    Args:
        sequences: list of float arrays, each (T, N_i, 3) metres (same T), e.g. driving,
            target repeated, output.
        faces: list of int arrays (F_i, 3), one per sequence.
        titles, colours: optional labels and hex colours per sequence.
        label: the slider's description. values: optional (T,) numbers shown beside it.

    Returns:
        An ipywidgets VBox: the title line, the renderer, then Play + slider.
        `.frame_slider` is the slider and `.meshes` the pythreejs Meshes, one per sequence.

    Raises:
        ValueError: sequences of different lengths, or shapes that do not fit.
    """
    import ipywidgets as w

    sequences = [np.asarray(s) for s in sequences]
    if not sequences:
        raise ValueError("sequence_player needs at least one sequence")
    if len(faces) != len(sequences):
        raise ValueError(f"one faces array per sequence: {len(sequences)} sequences, {len(faces)} faces")
    for i, s in enumerate(sequences):
        if s.ndim != 3 or s.shape[-1] != 3:
            raise ValueError(f"sequence {i} must have shape (T, N, 3), got {s.shape}")
        _check_mesh(s[0], faces[i], f"sequence {i}")
    t = sequences[0].shape[0]
    if any(s.shape[0] != t for s in sequences):
        raise ValueError(f"every sequence needs the same number of frames, got {[s.shape[0] for s in sequences]}")
    if titles is not None and len(titles) != len(sequences):
        raise ValueError(f"one title per sequence: {len(sequences)} sequences, {len(titles)} titles")
    colours = colours or [list(COLOURS.values())[i % 3] for i in range(len(sequences))]
    step = _spacing([s[0] for s in sequences])
    x0 = -step * (len(sequences) - 1) / 2
    # Centre each sequence once (on its first frame), so the motion of the root still shows.
    centres = [_bbox_centre(s[0]) for s in sequences]
    objs = [mesh_object(s[0], f, c, offset=np.array([x0 + i * step, 0.0, 0.0]) - ctr)
            for i, (s, f, c, ctr) in enumerate(zip(sequences, faces, colours, centres))]
    view = scene_view(objs, width, height, distance=_distance(len(objs), width, height, step))
    if values is not None and len(values) != t:
        raise ValueError(f"values needs one number per frame ({t}), got {len(values)}")
    play = w.Play(min=0, max=t - 1, step=1, interval=int(1000 / fps), description="play")
    slider = w.IntSlider(min=0, max=t - 1, description=label)
    w.jslink((play, "value"), (slider, "value"))
    readout = w.HTML("" if values is None else f"{label} = {values[0]:.3g}")

    def show(change):
        k = change["new"]
        for obj, seq, f in zip(objs, sequences, faces):
            set_vertices(obj, seq[k], f)
        if values is not None:
            readout.value = f"{label} = {values[k]:.3g}"

    slider.observe(show, names="value")
    box = w.VBox([_label(titles, colours), view, w.HBox([play, slider, readout])])
    box.frame_slider, box.meshes = slider, objs
    return box


def body_explorer(template, parameters=("height", "leg_length", "arm_girth", "belly"),
                  families=None, duration=2.0, colour=COLOURS["target"], width=480, height=480):
    """Sliders for shape parameters and for time in a motion family, driving one 3-D body.

    Every change re-poses the template with ``data_gen.pose`` (shape A, motion family at
    its default parameters, time t) and moves the mesh's vertices.

    Args:
        template: a ``data_gen.Template``, e.g. ``data_gen.humanoid("small")``.
        parameters: names of ``data_gen.Shape`` fields to expose; each slider spans the
            sampling range mean +- 2.5 sd (``data_gen.DISTRIBUTION``).
        families: motion family names for the drop-down (default: all of them).
        duration: length of the time slider, seconds.

    Returns:
        An ipywidgets VBox (renderer beside the controls) with `.sliders` (name -> slider,
        the shape parameters plus "time"), `.family` (the drop-down), `.mesh` (the pythreejs
        Mesh) and `.vertices()` (the current posed vertices, (N, 3) metres).
    """
    import ipywidgets as w

    from data_gen import FAMILIES, FPS, DISTRIBUTION, Motion, Shape, pose
    from data_gen.shapes import TRUNCATION

    unknown = sorted(set(parameters) - set(DISTRIBUTION))
    if unknown:
        raise ValueError(f"unknown shape parameters {unknown}; known: {sorted(DISTRIBUTION)}")
    families = tuple(families or FAMILIES)
    if not families or any(f not in FAMILIES for f in families):
        raise ValueError(f"families must be names from data_gen.FAMILIES, got {families}")
    sliders = {}
    for name in parameters:
        mean, sd = DISTRIBUTION[name]
        sliders[name] = w.FloatSlider(value=mean, min=max(mean - TRUNCATION * sd, 0.0), max=mean + TRUNCATION * sd,
                                      step=sd / 10, description=name, readout_format=".3f",
                                      continuous_update=False)
    sliders["time"] = w.FloatSlider(value=0.0, min=0.0, max=duration, step=1.0 / FPS, description="time (s)",
                                    readout_format=".2f")
    family = w.Dropdown(options=families, value=families[0], description="motion")

    def vertices():
        shape = Shape(**{n: sliders[n].value for n in parameters})
        return pose(template, shape, Motion(family.value), [sliders["time"].value])[0]  # (N, 3)

    first = vertices()
    mesh = mesh_object(first, template.faces, colour, offset=-_bbox_centre(first))
    view = scene_view([mesh], width, height, distance=_distance(1, width, height, 1.0))

    def update(_change=None):
        set_vertices(mesh, vertices(), template.faces)

    for s in sliders.values():
        s.observe(update, names="value")
    family.observe(update, names="value")
    box = w.HBox([view, w.VBox([family, *sliders.values()])])
    box.sliders, box.family, box.mesh, box.vertices = sliders, family, mesh, vertices
    return box


