"""The twist gain (lart_mini.pipeline.twist): a twisted tube is turned further by the gain, a
swung one is left as it is, the result follows vertex order, translation and scale, and
`transfer` and the CLI apply the same maths."""
import numpy as np
import pytest
import torch
import trimesh

from helpers import tiny_float64_inputs, tiny_wrapped_model
from lart_mini import transfer
from lart_mini.cli import main as cli
from lart_mini.meshes.validate import InputError
from lart_mini.network.losses import centre
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.twist import TwistGain, rotations, twist_angles

#: The tube's pieces reach half its surface's square root (15 cm): a piece is then longer
#: than the tube is thick, as an arm's are on a body (the package's 0.1 of a body's area).
RADIUS = 0.5


def _tube():
    """(vertices (N, 3) float64, faces (F, 3)): a closed tube 0.6 m long along y, 4 cm in radius,
    its vertices moved by 0.1 mm at random: no exact distance ties, which the farthest-point
    anchors would break by vertex order (or by float rounding at another scale)."""
    tube = trimesh.creation.cylinder(radius=0.04, height=0.6, sections=24)
    v, f = trimesh.remesh.subdivide_to_size(tube.vertices, tube.faces, 0.02)
    v = np.asarray(v)[:, [0, 2, 1]]  # the cylinder's axis (z) made y
    return v + 1e-4 * np.random.default_rng(5).standard_normal(v.shape), np.asarray(f)


def _turn_about_y(before, after):
    """The median angle (radians) by which points turned about the y axis."""
    return float(np.median(np.arctan2(before[:, 2], before[:, 0]) - np.arctan2(after[:, 2], after[:, 0])))


def test_twist_angles_split_a_rotation_into_swing_and_twist():
    axis = np.array([0.0, 1.0, 0.0])
    for theta in (0.4, -1.1, 2.5):
        for swing in (0.0, 0.7):
            r = rotations(np.array([1.0, 0.0, 0.0]), np.array(swing)) @ rotations(axis, np.array(theta))
            assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
            assert twist_angles(r, axis) == pytest.approx(theta, abs=1e-9)
            assert twist_angles(r, -axis) == pytest.approx(-theta, abs=1e-9)  # the axis's sign is the angle's


def test_a_twisted_tube_is_turned_further_by_the_gain():
    v, f = _tube()
    twisted = v @ rotations(np.array([0.0, 1.0, 0.0]), np.array(0.3)).T
    answer = torch.from_numpy(twisted)
    assert torch.equal(TwistGain(v, f, gain=0.0, radius=RADIUS)(answer), answer)
    turns = []
    for gain in (0.5, 1.0):
        fix = TwistGain(v, f, gain=gain, radius=RADIUS)
        assert np.median(fix.elongation) > 0.7 and fix.elongation.min() < 0.5  # long pieces; the caps' are discs
        out = fix(answer).numpy()
        middle = np.abs(v[:, 1]) < 0.15
        turns.append(_turn_about_y(v[middle], out[middle]))
        # turned on about the axis only: every point keeps its distance from it and its height
        assert np.allclose(np.linalg.norm(out[:, [0, 2]], axis=1), np.linalg.norm(v[:, [0, 2]], axis=1), atol=2e-3)
        assert np.allclose(out[:, 1], v[:, 1], atol=2e-4)  # 0.2 mm: the pieces' axes are a discrete mesh's
    # the further turn is gain x elongation x 0.3, the pieces' elongation about 0.77 along the middle
    assert 0.3 * 1.2 < turns[0] < 0.3 * 1.45 and 0.3 * 1.4 < turns[1] < 0.3 * 1.9


def test_a_swung_tube_and_a_shifted_one_are_left_as_they_are():
    v, f = _tube()
    fix = TwistGain(v, f, radius=RADIUS)
    swung = v @ rotations(np.array([1.0, 0.0, 0.0]), np.array(0.6)).T + [0.1, 0.2, -0.3]
    frames = torch.from_numpy(np.stack([swung, v]))  # (T, N, 3)
    out = fix(frames)
    assert out.shape == frames.shape and out.dtype == torch.float64
    # a swing has no twist about a straight tube's axis: at most 0.5 mm moved (the pieces' axes
    # are a discrete mesh's), against the 18 cm the swing moved the tube's ends
    assert float((out - frames).abs().max()) < 5e-4


def test_the_correction_follows_vertex_order_translation_and_scale():
    v, f = _tube()
    rng = np.random.default_rng(0)
    answer = torch.from_numpy(v @ rotations(np.array([0.1, 1.0, 0.0]) / np.hypot(0.1, 1.0), np.array(0.4)).T
                              + 0.002 * rng.standard_normal(v.shape))
    out = TwistGain(v, f, radius=RADIUS)(answer)
    assert float((out - answer).abs().max()) > 1e-3
    perm = rng.permutation(len(v))
    shuffled = TwistGain(v[perm], np.argsort(perm)[f], radius=RADIUS)(answer[perm])
    assert float((shuffled - out[perm]).abs().max()) < 1e-9
    shift = torch.tensor([0.3, -0.2, 0.1], dtype=torch.float64)
    assert float((TwistGain(v + shift.numpy(), f, radius=RADIUS)(answer + shift) - (out + shift)).abs().max()) < 1e-9
    for s in (0.1, 100.0):  # a hand-sized copy, or the tube in centimetres
        assert float((TwistGain(s * v, f, radius=RADIUS)(s * answer) - s * out).abs().max()) < 1e-9 * s


def test_bad_inputs_get_clear_errors():
    v, f = _tube()
    with pytest.raises(InputError, match="target faces"):
        TwistGain(v, f + len(v))
    with pytest.raises(InputError, match="gain"):
        TwistGain(v, f, gain=-0.5)
    with pytest.raises(InputError, match="radius"):
        TwistGain(v, f, radius=0.0)
    with pytest.raises(InputError, match="shape"):
        TwistGain(v, f)(torch.zeros(2, len(v) + 1, 3))


def test_transfer_turns_the_centred_answer_last_and_needs_the_faces():
    model = tiny_wrapped_model()
    driving, _ = tiny_float64_inputs()
    v, f = _tube()
    target = torch.from_numpy(v)[None].expand(2, -1, -1).contiguous()
    with pytest.raises(InputError, match="twist needs the target's triangles"):
        transfer(model, driving, target, twist=True)
    plain = transfer(model, driving, target)
    out = transfer(model, driving, target, twist=True, target_faces=torch.from_numpy(f))
    centred = centre(target)
    for b in range(2):  # within a micrometre: two runs of transfer agree to ~1e-8 m (the tiny model's norms)
        assert float((out[b] - TwistGain(centred[b], f)(plain[b])).abs().max()) < 1e-6
    assert float((out - plain).abs().max()) > 1e-5  # the untrained answer's pieces are twisted: turned on


def test_evaluate_scores_the_turned_answer():
    model = tiny_wrapped_model().float()
    plain = evaluate(model, "seen", samples=2, batch_size=2)
    turned = evaluate(model, "seen", samples=2, batch_size=2, twist=True)
    assert turned["no_motion_pmd"] == plain["no_motion_pmd"]
    assert turned["normal_error_deg"] != plain["normal_error_deg"]
    # the one-sample-at-a-time path (through `transfer`) scores the same answers
    windowed = evaluate(model, "seen", samples=2, batch_size=2, twist=True, window=3)
    assert windowed["pmd"] == pytest.approx(turned["pmd"], rel=1e-4)


def test_cli_transfer_twist_writes_the_turned_answer(tmp_path):
    v, f = _tube()
    mesh = tmp_path / "tube.obj"
    trimesh.Trimesh(v, f, process=False).export(mesh)
    outs = {}
    for flag in ([], ["--twist"]):
        out = tmp_path / f"out{len(flag)}"
        command = ["transfer", "--motion", "walk", "--frames", "3", "--target", str(mesh), "--out", str(out), *flag]
        assert cli(command) == 0
        outs[bool(flag)] = np.stack([trimesh.load(p, process=False).vertices for p in sorted(out.glob("frame_*.obj"))])
    assert outs[True].shape == outs[False].shape
    assert np.abs(outs[True] - outs[False]).max() > 1e-5
