"""Matplotlib stills of meshes: a shaded orthographic view and a grid of shapes x poses.

Flat shading with a painter's sort in 2-D (a PolyCollection) is much faster than mplot3d
for tens of thousands of faces and looks the same from a fixed camera.
"""
from __future__ import annotations

import numpy as np


def view_matrix(azimuth: float = 25.0, elevation: float = 10.0) -> np.ndarray:
    """(3, 3) rotation taking world (Y up, facing +Z) to screen (x right, y up, z to viewer)."""
    a, e = np.radians(azimuth), np.radians(elevation)
    ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    rx = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    return rx @ ry


def draw_mesh(ax, vertices, faces, colour=(0.55, 0.7, 0.9), azimuth=25.0, elevation=10.0,
              offset=(0.0, 0.0), face_colours=None):
    """Draw one mesh, flat shaded, on a 2-D matplotlib axis.

    Args:
        ax: a matplotlib Axes (kept with equal aspect by the caller).
        vertices: float array of shape (N, 3), metres.
        faces: int array of shape (F, 3).
        colour: RGB base colour, or `face_colours` (F, 3) for per-face colours.
        offset: (dx, dy) screen shift in metres, to lay several meshes side by side.
    """
    from matplotlib.collections import PolyCollection  # matplotlib loads when something is drawn
    v = np.asarray(vertices, dtype=np.float64) @ view_matrix(azimuth, elevation).T
    tri = v[np.asarray(faces)]  # (F, 3, 3)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    visible = normals[:, 2] > 0  # back faces of a closed mesh are hidden anyway
    light = np.array([-0.4, 0.6, 0.7]) / np.linalg.norm([-0.4, 0.6, 0.7])
    shade = 0.35 + 0.65 * np.clip(normals @ light, 0.0, 1.0)
    base = np.broadcast_to(np.asarray(colour, dtype=np.float64), (len(tri), 3)) \
        if face_colours is None else np.asarray(face_colours, dtype=np.float64)
    rgb = np.clip(base * shade[:, None], 0, 1)
    order = np.argsort(tri[visible, :, 2].mean(axis=1))  # far to near
    polys = tri[visible][order, :, :2] + np.asarray(offset)
    # Edges drawn in the face colour close the hairline gaps antialiasing leaves between faces.
    ax.add_collection(PolyCollection(polys, facecolors=rgb[visible][order],
                                     edgecolors=rgb[visible][order], linewidths=0.3))
    return polys


def render_grid(rows, faces, path=None, titles=None, azimuth=25.0, elevation=10.0, cell=1.4):
    """Render a grid of meshes (e.g. shapes x poses) to a PNG.

    Args:
        rows: nested list, rows[i][j] a float array of shape (N, 3), metres.
        faces: int array of shape (F, 3), shared by every mesh.
        path: where to write the PNG; None to return the figure only.
        titles: optional nested list of strings like `rows`.

    Returns:
        The matplotlib Figure.
    """
    import matplotlib.pyplot as plt
    n_rows, n_cols = len(rows), max(len(r) for r in rows)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(cell * n_cols, cell * 1.4 * n_rows), squeeze=False)
    boxes = {}
    for i, row in enumerate(rows):
        for j in range(n_cols):
            axes[i][j].set_axis_off()
            if j < len(row):
                verts = np.asarray(row[j])
                polys = draw_mesh(axes[i][j], verts - verts.mean(axis=0), faces,
                                  azimuth=azimuth, elevation=elevation).reshape(-1, 2)
                boxes[i, j] = (polys.min(0), polys.max(0))
    # One scale for every cell, so a tall body looks taller than a short one.
    half = max(max(hi - lo) for lo, hi in boxes.values()) / 2 + 0.03
    for (i, j), (lo, hi) in boxes.items():
        ax, c = axes[i][j], (lo + hi) / 2
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ax.set_aspect("equal")
        if titles is not None:
            ax.set_title(titles[i][j], fontsize=7)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
