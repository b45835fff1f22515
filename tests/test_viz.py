"""The notebook viewers build and respond in Python (no browser): lart_mini.viz.

A slider change must reach the pythreejs geometry (that array is what the browser draws),
the matplotlib still must hold drawn polygons, and bad input must fail loudly.
"""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

from lart_mini import viz  # noqa: E402

# An octahedron: 6 vertices, 8 outward faces; small enough to check by hand.
OCT_V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float) * 0.3
OCT_F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                  [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def _sequence(t=5, scale=0.1):
    """(T, 6, 3): the octahedron translated and stretched differently at every frame."""
    k = np.arange(t, dtype=float)[:, None, None]
    return OCT_V[None] * (1 + scale * k) + np.array([0.0, 0.05, 0.0]) * k


def test_vertex_normals_point_outwards_with_unit_length():
    n = viz.vertex_normals(OCT_V, OCT_F)
    assert n.dtype == np.float32 and n.shape == (6, 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-6)
    np.testing.assert_allclose(n, OCT_V / 0.3, atol=1e-6)  # a vertex normal of a centred octahedron


def test_mesh_object_holds_plain_float32_buffers():
    obj = viz.mesh_object(OCT_V, OCT_F, vertex_colours=np.full((6, 3), 0.5), offset=(1.0, 0, 0))
    attrs = obj.geometry.attributes
    assert attrs["position"].array.dtype == np.float32
    assert attrs["normal"].array.shape == (6, 3)
    assert attrs["index"].array.dtype == np.uint32 and attrs["index"].array.shape == (24,)
    assert attrs["color"].array.shape == (6, 3)
    assert tuple(obj.position) == (1.0, 0.0, 0.0)


def test_sequence_player_slider_moves_the_geometry():
    seq_a, seq_b = _sequence(), _sequence()[:, ::-1] * 1.5  # different vertex order and size
    player = viz.sequence_player([seq_a, seq_b], [OCT_F, OCT_F], titles=["a", "b"])
    pos = [m.geometry.attributes["position"] for m in player.meshes]
    np.testing.assert_allclose(pos[0].array, seq_a[0], rtol=1e-6)
    player.frame_slider.value = 3
    np.testing.assert_allclose(pos[0].array, seq_a[3], rtol=1e-6)
    np.testing.assert_allclose(pos[1].array, seq_b[3], rtol=1e-6)
    assert pos[0].array.dtype == np.float32
    normals = player.meshes[1].geometry.attributes["normal"].array
    np.testing.assert_allclose(normals, viz.vertex_normals(seq_b[3], OCT_F), atol=1e-6)
    # meshes side by side, each centred on its first frame
    xs = [m.position[0] for m in player.meshes]
    assert xs[0] < xs[1]
    assert player.frame_slider.max == 4


def test_sequence_player_rejects_bad_input():
    with pytest.raises(ValueError, match="same number of frames"):
        viz.sequence_player([_sequence(5), _sequence(4)], [OCT_F, OCT_F])
    with pytest.raises(ValueError, match="one faces array per sequence"):
        viz.sequence_player([_sequence(5), _sequence(5)], [OCT_F])
    with pytest.raises(ValueError, match=r"\(T, N, 3\)"):
        viz.sequence_player([OCT_V], [OCT_F])
    with pytest.raises(ValueError, match="face indices"):
        viz.sequence_player([_sequence(2)], [OCT_F + 1])


def test_set_vertices_rejects_a_different_vertex_count():
    obj = viz.mesh_object(OCT_V, OCT_F)
    with pytest.raises(ValueError, match="shape"):
        viz.set_vertices(obj, OCT_V[:5], OCT_F[:1])


def test_still_draws_polygons():
    fig = viz.still([OCT_V, _sequence()[4]], [OCT_F, OCT_F], titles=["a", "b"])
    try:
        collections = [c for c in fig.axes[0].collections if isinstance(c, PolyCollection)]
        assert len(collections) == 2
        # a convex closed mesh shows about half its faces from any view, never none
        assert all(0 < len(c.get_paths()) <= len(OCT_F) for c in collections)
        assert [t.get_text() for t in fig.axes[0].texts] == ["a", "b"]
    finally:
        plt.close(fig)
    with pytest.raises(ValueError, match="one faces array per mesh"):
        viz.still([OCT_V, OCT_V], [OCT_F])


def test_correspondence_colours_are_convex_mixes():
    rng = np.random.default_rng(0)
    driving = rng.normal(size=(7, 3))
    logits = rng.normal(size=(11, 7)) * 3
    weights = np.exp(logits) / np.exp(logits).sum(1, keepdims=True)  # rows on the simplex
    src, dst = viz.correspondence_colours(driving, weights)
    assert src.shape == (7, 3) and dst.shape == (11, 3)
    assert src.min() >= 0 and src.max() <= 1
    np.testing.assert_allclose(src.min(0), 0.0, atol=1e-12)  # the bounding box spans [0, 1]
    np.testing.assert_allclose(src.max(0), 1.0, atol=1e-12)
    np.testing.assert_allclose(dst, weights @ src, atol=1e-12)
    # a convex mix lies inside the box of the colours it mixes
    assert np.all(dst >= src.min(0) - 1e-12) and np.all(dst <= src.max(0) + 1e-12)
    one_hot = np.eye(7)[rng.integers(0, 7, size=11)]
    np.testing.assert_allclose(viz.correspondence_colours(driving, one_hot)[1], one_hot @ src)
    with pytest.raises(ValueError, match="weights must have shape"):
        viz.correspondence_colours(driving, weights[:, :5])


def test_body_explorer_sliders_repose_the_body():
    from data_gen import Motion, Shape, humanoid, pose

    template = humanoid("small")
    box = viz.body_explorer(template, parameters=("height", "belly"), families=("squat", "walk"))
    position = box.mesh.geometry.attributes["position"]
    rest_height = np.ptp(position.array[:, 1])
    box.sliders["height"].value = box.sliders["height"].max
    assert np.ptp(position.array[:, 1]) > rest_height + 0.1
    box.family.value = "walk"
    box.sliders["time"].value = 0.5
    expected = pose(template, Shape(height=box.sliders["height"].max), Motion("walk"), [0.5])[0]
    np.testing.assert_allclose(position.array, expected, atol=1e-5)
    with pytest.raises(ValueError, match="unknown shape parameters"):
        viz.body_explorer(template, parameters=("wingspan",))
