"""matplotlib stills: the offline twin of every 3-D widget, and correspondence colours.

A reader without a live kernel (GitHub, a docs site) sees these, since pythreejs widget
state cannot be embedded in a static page.

Dimensions: N vertices, F faces.
"""
from __future__ import annotations

import textwrap

import numpy as np

from data_gen.render import draw_mesh

from .common import COLOURS, _bbox_centre, _check_mesh, _spacing


def still(meshes, faces, titles=None, colours=None, path=None, azimuth=20.0, size=2.2):
    """A matplotlib still of meshes side by side (the offline twin of a 3-D widget).

    Each mesh is centred on its bounding-box centre. In a notebook, call ``plt.show()``
    after it (returning the figure as a cell's last value would show it twice).

    Args:
        meshes: list of float arrays (N_i, 3), metres.
        faces: list of int arrays (F_i, 3), one per mesh.
        titles, colours: optional labels and colours per mesh.
        path: optional PNG path.

    Returns:
        The matplotlib Figure (one Axes holding one PolyCollection per mesh).
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb

    if len(faces) != len(meshes):
        raise ValueError(f"one faces array per mesh: {len(meshes)} meshes, {len(faces)} faces")
    meshes = [_check_mesh(m, f, f"mesh {i}")[0] for i, (m, f) in enumerate(zip(meshes, faces))]
    colours = colours or [list(COLOURS.values())[i % 3] for i in range(len(meshes))]
    step = max(_spacing(meshes), 0.8)  # room for a wrapped title under each mesh's slot
    top = max(float(np.ptp(m[:, 1])) for m in meshes) / 2
    lo, hi = -top - 0.05, top + (0.3 if titles else 0.05)
    inches_per_metre = size * 1.25 / (hi - lo)
    fig, ax = plt.subplots(figsize=(inches_per_metre * step * len(meshes), size * 1.25))
    fig.subplots_adjust(0, 0, 1, 1)
    for i, (m, f, c) in enumerate(zip(meshes, faces, colours)):
        draw_mesh(ax, m - _bbox_centre(m), f, colour=to_rgb(c), azimuth=azimuth, offset=(i * step, 0.0))
        if titles:
            ax.text(i * step, top + 0.06, textwrap.fill(str(titles[i]), 14), ha="center", va="bottom", fontsize=8)
    ax.set_xlim(-step / 2, step * (len(meshes) - 0.5))
    ax.set_ylim(lo, hi)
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
    driving, weights = np.asarray(driving, dtype=np.float64), np.asarray(weights, dtype=np.float64)
    if driving.ndim != 2 or driving.shape[1] != 3:
        raise ValueError(f"driving must have shape (N1, 3), got {driving.shape}")
    if weights.ndim != 2 or weights.shape[1] != driving.shape[0]:
        raise ValueError(f"weights must have shape (N2, {driving.shape[0]}), got {weights.shape}")
    lo, hi = driving.min(0), driving.max(0)
    src = (driving - lo) / np.maximum(hi - lo, 1e-9)
    return src, np.clip(weights @ src, 0.0, 1.0)
