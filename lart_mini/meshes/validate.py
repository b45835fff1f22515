"""Checking what a user hands the package: meshes, sequences, faces.

Every public entry (``transfer``, ``interpolate``, ``denoise``, ``load_mesh``, the exports
and the CLI) runs its inputs through these checks, so a bad input fails at once with an
`InputError` that names the argument and says what was expected, instead of a shape error
deep inside a layer or, worse, a silent NaN.

Scale (documented policy): the model was trained in metres on bodies of a known size
(`HUMAN_SCALE`: largest bounding-box side 0.3 to 3 m, a factor of ten, so exactly one power
of ten brings any size into it). A mesh whose largest side lies outside that range is
assumed to be in other units (mm, cm, ...): it is rescaled by that power of ten, with a `ScaleWarning`, and results come back in
the caller's units. A mesh of zero extent is refused.

Dimensions: T frames, N vertices, F faces.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import torch

from data_gen.domains import domain

#: Largest bounding-box side (metres) of the bodies the human model was trained on, with margin
#: (each domain has its own: data_gen.domain(name).scale).
HUMAN_SCALE = domain("human").scale
#: Below this largest side (metres) a mesh is a point, not a shape.
MIN_EXTENT = 1e-6


class InputError(ValueError):
    """An input the package cannot use; the message names the argument and what was expected."""


class ScaleWarning(UserWarning):
    """A mesh was rescaled to the model's units (see the module docstring)."""


def _as_array(x, name: str) -> np.ndarray:
    if isinstance(x, torch.Tensor):
        x = x.detach().cpu().numpy()
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as err:  # ragged nested lists and the like
        raise InputError(f"{name} must be an array of numbers, got {type(x).__name__} ({err})") from None
    if arr.dtype == object:
        raise InputError(f"{name} must be an array of numbers, got a ragged or mixed sequence "
                         "(do all frames have the same number of vertices?)")
    return arr


def check_points(x, name: str, dims: tuple[int, ...] = (2,), min_vertices: int = 4,
                 expected: str | None = None) -> torch.Tensor:
    """Vertices as float32: last axis 3, a number of dimensions in `dims`, finite, >= min_vertices.

    Args:
        x: array-like of shape (N, 3) (dims 2), (T, N, 3) (dims 3) or (B, T, N, 3) (dims 4).
        name: the argument's name, for the message.
        expected: the accepted shapes in words, e.g. "(N2, 3) or (B, N2, 3)"; derived from
            `dims` when None.

    Returns:
        FloatTensor (float32) of the same shape, on the CPU unless x was a tensor elsewhere.
    """
    device = x.device if isinstance(x, torch.Tensor) else torch.device("cpu")
    if isinstance(x, (list, tuple)) and x and all(hasattr(f, "shape") for f in x):
        counts = [np.shape(f)[0] if np.ndim(f) else 0 for f in x]
        if len(set(counts)) > 1:
            bad = next(i for i, c in enumerate(counts) if c != counts[0])
            raise InputError(f"{name}: frame {bad} has {counts[bad]} vertices but frame 0 has {counts[0]}; "
                             "every frame of a sequence must have the same vertices")
    arr = _as_array(x, name)
    shapes = {2: "(N, 3)", 3: "(T, N, 3)", 4: "(B, T, N, 3)"}
    expected = expected or " or ".join(shapes.get(d, f"{d} dimensions") for d in dims)
    if arr.ndim not in dims or arr.shape[-1] != 3:
        raise InputError(f"{name} must have shape {expected} (xyz last), got shape {tuple(arr.shape)}")
    if not (np.issubdtype(arr.dtype, np.floating)):
        raise InputError(f"{name} must hold floating point coordinates (metres), got dtype {arr.dtype}")
    if arr.shape[-2] < min_vertices:
        raise InputError(f"{name} must have at least {min_vertices} vertices, got {arr.shape[-2]}")
    if 0 in arr.shape:
        raise InputError(f"{name} is empty: shape {tuple(arr.shape)}")
    finite = np.isfinite(arr).all(axis=-1)
    if not finite.all():
        first = tuple(int(i) for i in np.argwhere(~finite)[0])
        raise InputError(f"{name} holds {int((~finite).sum())} vertices with NaN or inf coordinates "
                         f"(first at index {first})")
    return torch.as_tensor(arr, dtype=torch.float32).to(device)


def check_faces(faces, n_vertices: int, name: str = "faces") -> np.ndarray:
    """Triangles as int64 (F, 3), each index in [0, n_vertices)."""
    arr = _as_array(faces, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name} must be triangles of shape (F, 3), got shape {tuple(arr.shape)}"
                         + (" (quads or polygons? triangulate them first)" if arr.ndim == 2 else ""))
    if arr.shape[0] == 0:
        raise InputError(f"{name} is empty: a mesh needs at least one triangle")
    if not np.issubdtype(arr.dtype, np.integer):
        if not (np.issubdtype(arr.dtype, np.floating) and np.array_equal(arr, np.round(arr))):
            raise InputError(f"{name} must hold integer vertex indices, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    if arr.min() < 0 or arr.max() >= n_vertices:
        raise InputError(f"{name} index vertices 0..{n_vertices - 1}, but hold indices "
                         f"{int(arr.min())}..{int(arr.max())}")
    return arr


def extent(x: torch.Tensor) -> float:
    """Largest bounding-box side over all frames (metres if x is in metres)."""
    flat = x.reshape(-1, 3)
    return float((flat.amax(0) - flat.amin(0)).max())


def scale_factor(x: torch.Tensor, name: str, scale: tuple[float, float] = HUMAN_SCALE) -> float:
    """The power of ten to multiply x by so its extent falls in `scale` (1.0 when it already does).

    `scale` should span a factor of ten (hi = 10 lo), so one power of ten always fits.
    Warns with ScaleWarning when the factor is not 1; refuses zero extent.
    """
    size = extent(x)
    if size < MIN_EXTENT:
        raise InputError(f"{name} has zero extent (all vertices within {MIN_EXTENT} of one point)")
    lo, hi = scale
    if lo <= size <= hi:
        return 1.0
    factor = 10.0 ** math.floor(math.log10(hi / size))  # size * factor in (hi / 10, hi]
    warnings.warn(f"{name} is {size:.4g} units across, outside the model's {lo}-{hi} m; treating it as "
                  f"being in units of {factor:g} m (scaled by {factor:g}; results come back in your units)",
                  ScaleWarning, stacklevel=4)  # past transfer and its no_grad wrapper
    return factor


class MeshWarning(UserWarning):
    """A mesh was usable but changed or suspicious (merged parts, dropped vertices, non-manifold)."""
