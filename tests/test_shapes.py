"""The shape space: documented ranges, human proportions, no NaN or inverted parts."""
import numpy as np
import trimesh

from data_gen import DISTRIBUTION, Shape, humanoid, sample_shape, shaped_rest
from data_gen.shapes import TRUNCATION


def _extreme(sign_per_param):
    values = {k: m + s * TRUNCATION * sd for (k, (m, sd)), s in zip(DISTRIBUTION.items(), sign_per_param)}
    values["belly"] = max(values["belly"], 0.0)
    return Shape(**values)


def test_at_least_eight_parameters_and_sampling_within_range():
    assert len(DISTRIBUTION) >= 8
    rng = np.random.default_rng(0)
    shapes = [sample_shape(rng) for _ in range(500)]
    heights = np.array([s.height for s in shapes])
    assert 1.5 <= heights.min() and heights.max() <= 1.95
    for name, (mean, sd) in DISTRIBUTION.items():
        v = np.array([getattr(s, name) for s in shapes])
        assert v.max() <= mean + TRUNCATION * sd + 1e-12
        assert abs(v.mean() - mean) < 0.25 * sd + (0.01 if name == "belly" else 0)


def test_height_is_exact_and_mean_shape_is_the_template_scaled():
    t = humanoid("small")
    verts, sk = shaped_rest(t, Shape(height=1.8))
    assert abs(np.ptp(verts[:, 1]) - 1.8) < 1e-9
    assert abs(verts[:, 1].min()) < 1e-12
    # factors of 1 and no belly: only the uniform stature scale remains
    neutral, _ = shaped_rest(t, Shape(height=np.ptp(t.vertices[:, 1]), belly=0.0))
    np.testing.assert_allclose(neutral - neutral.min(0)[None] * [0, 1, 0],
                               t.vertices - t.vertices.min(0)[None] * [0, 1, 0], atol=1e-9)


def test_shapes_are_finite_closed_and_not_inverted_over_the_whole_range():
    t = humanoid("small")
    rng = np.random.default_rng(1)
    base = trimesh.Trimesh(t.vertices, t.faces, process=False)
    candidates = [_extreme(rng.choice([-1, 1], size=len(DISTRIBUTION))) for _ in range(12)]
    candidates += [sample_shape(rng) for _ in range(12)]
    for shape in candidates:
        verts, sk = shaped_rest(t, shape)
        assert np.isfinite(verts).all() and np.isfinite(sk.rest_joints).all()
        mesh = trimesh.Trimesh(verts, t.faces, process=False)
        # no face flipped relative to the template, none collapsed
        dots = np.sum(mesh.face_normals * base.face_normals, axis=1)
        assert dots.min() > 0.0, shape
        assert (mesh.area_faces / base.area_faces).min() > 0.1
        assert 0.4 * base.volume < mesh.volume < 3.0 * base.volume


def test_shape_parameters_act_where_they_say():
    t = humanoid("small")
    tall_legs, sk1 = shaped_rest(t, Shape(leg_length=1.1, height=1.72))
    short_legs, sk2 = shaped_rest(t, Shape(leg_length=0.9, height=1.72))
    pelvis = 0
    assert sk1.rest_joints[pelvis, 1] > sk2.rest_joints[pelvis, 1] + 0.05
    wide, _ = shaped_rest(t, Shape(torso_girth=1.2))
    slim, _ = shaped_rest(t, Shape(torso_girth=0.8))
    assert _waist_width(wide) > _waist_width(slim) + 0.03


def _waist_width(v):
    """Width (m) of the torso 1.1 m up, ignoring the arms beside it."""
    band = v[(np.abs(v[:, 1] - 1.1) < 0.03) & (np.abs(v[:, 0]) < 0.25)]
    return np.ptp(band[:, 0])
