"""Bad input gets a clear InputError naming the argument; hypothesis over the validators."""
import warnings

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lart_mini import LART, LARTConfig
from lart_mini.cli import main as cli
from lart_mini.pipeline.inference import denoise, interpolate, transfer
from lart_mini.meshes.validate import HUMAN_SCALE, InputError, ScaleWarning, check_faces, check_points, scale_factor


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return LART(LARTConfig(channels=16, encoder_widths=(8, 8), temporal_heads=2, max_keys=32)).eval()


def _body(n=50, t=None, seed=0):
    rng = np.random.default_rng(seed)
    shape = (n, 3) if t is None else (t, n, 3)
    return (0.3 * rng.standard_normal(shape)).astype(np.float32)


BAD_POINTS = [  # (what, value, words the message must hold)
    ("2-D instead of 3-D", np.zeros((5, 2), np.float32), ["target", "shape (N, 3)", "(5, 2)"]),
    ("1-D", np.zeros(12, np.float32), ["target", "(12,)"]),
    ("4-D", np.zeros((1, 2, 5, 3), np.float32), ["target", "(1, 2, 5, 3)"]),
    ("3 vertices", _body(3), ["target", "at least 4 vertices", "got 3"]),
    ("empty", np.zeros((0, 3), np.float32), ["target", "got 0"]),
    ("NaN", np.where(np.arange(150).reshape(50, 3) == 40, np.nan, _body()), ["target", "NaN or inf", "index (13,)"]),
    ("inf", np.where(np.arange(150).reshape(50, 3) == 0, np.inf, _body()), ["target", "NaN or inf"]),
    ("integers", np.ones((50, 3), np.int64), ["target", "floating point", "int64"]),
    ("booleans", np.ones((50, 3), bool), ["target", "floating point", "bool"]),
    ("strings", np.full((50, 3), "a"), ["target", "floating point"]),
    ("complex", np.ones((50, 3), np.complex64), ["target", "floating point", "complex64"]),
    ("zero extent", np.ones((50, 3), np.float32), ["target", "zero extent"]),
]


@pytest.mark.parametrize("what, value, words", BAD_POINTS, ids=[b[0] for b in BAD_POINTS])
def test_transfer_names_a_bad_target(model, what, value, words):
    with pytest.raises(InputError) as err:
        transfer(model, _body(t=3), value)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_mismatched_frames_and_batches_are_named(model):
    frames = [_body(50), _body(49), _body(50)]
    with pytest.raises(InputError, match="frame 1 has 49 vertices but frame 0 has 50"):
        transfer(model, frames, _body(40))
    with pytest.raises(InputError, match="same batch size"):
        transfer(model, np.stack([_body(t=3)] * 2), np.stack([_body(40)] * 3))
    with pytest.raises(InputError, match="start and end"):
        interpolate(model, _body(50), _body(51), _body(40))
    with pytest.raises(InputError, match="steps"):
        interpolate(model, _body(50), _body(50), _body(40), steps=1)
    with pytest.raises(InputError, match="noisy"):
        denoise(model, _body(50), _body(40))  # one frame, not a sequence
    with pytest.raises(InputError, match="window"):
        transfer(model, _body(t=3), _body(40), window=0)


def test_the_model_itself_refuses_nan(model):
    d = torch.tensor(_body(t=3))[None]
    d[0, 1, 2, 0] = float("nan")
    with pytest.raises(InputError, match="driving holds NaN"):
        model(d, torch.tensor(_body(40))[None])


def test_millimetres_are_rescaled_with_a_warning_and_come_back_in_millimetres(model):
    drv, tgt = _body(t=3), _body(40)
    expected = transfer(model, drv, tgt)
    with pytest.warns(ScaleWarning, match=r"target is .* units across.*0\.001 m"):
        out = transfer(model, drv, tgt * 1000)
    torch.testing.assert_close(out, expected * 1000, rtol=1e-4, atol=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # human-scale input: no warning at all
        transfer(model, drv, tgt)


@given(size=st.floats(1e-5, 1e7))
def test_scale_factor_lands_every_size_in_range(size):
    x = torch.tensor([[0.0, 0, 0], [size, 0, 0], [0, size / 2, 0], [0, 0, size / 3]], dtype=torch.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScaleWarning)
        factor = scale_factor(x, "x")
    lo, hi = HUMAN_SCALE
    assert lo * (1 - 1e-9) <= size * factor <= hi * (1 + 1e-9)
    assert np.log10(factor) == pytest.approx(round(np.log10(factor)))  # a power of ten
    if lo <= size <= hi:
        assert factor == 1.0


@settings(suppress_health_check=[HealthCheck.too_slow], max_examples=60)
@given(arrays(np.float64, st.tuples(st.integers(0, 8), st.integers(0, 4)),
              elements=st.floats(allow_nan=True, allow_infinity=True, width=64)))
def test_check_points_accepts_exactly_the_valid_arrays(arr):
    valid = arr.ndim == 2 and arr.shape[1] == 3 and arr.shape[0] >= 4 and np.isfinite(arr).all()
    if valid:
        out = check_points(arr, "v")
        assert out.dtype == torch.float32 and tuple(out.shape) == arr.shape
    else:
        with pytest.raises(InputError, match="^v "):
            check_points(arr, "v")


@settings(max_examples=60)
@given(arrays(np.int64, st.tuples(st.integers(0, 6), st.integers(1, 4)), elements=st.integers(-3, 12)))
def test_check_faces_accepts_exactly_triangles_in_range(faces):
    n = 10
    valid = faces.shape[1] == 3 and faces.shape[0] >= 1 and faces.min() >= 0 and faces.max() < n
    if valid:
        assert check_faces(faces, n).shape == faces.shape
    else:
        with pytest.raises(InputError, match="faces"):
            check_faces(faces, n)


def test_non_integer_faces_are_refused():
    with pytest.raises(InputError, match="integer vertex indices"):
        check_faces(np.array([[0, 1, 2.5]]), 4)
    assert check_faces(np.array([[0.0, 1.0, 2.0]]), 4).dtype == np.int64  # whole floats are fine


def test_cli_answers_bad_meshes_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    code = cli(["transfer", "--motion", "walk", "--frames", "3", "--target", str(bad), "--out", str(tmp_path / "o.glb")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("lart-mini transfer: error: ")
    assert "Traceback" not in err
    code = cli(["transfer", "--motion", "moonwalk", "--target", str(bad), "--out", str(tmp_path / "o.glb")])
    assert code == 2 and "--motion must be one of" in capsys.readouterr().err
    code = cli(["transfer", "--target", str(bad), "--out", str(tmp_path / "o.glb")])
    assert code == 2 and "exactly one of --driving" in capsys.readouterr().err


def test_cli_shows_a_bug_as_a_traceback_and_a_bad_config_in_one_line(tmp_path, capsys, monkeypatch):
    import lart_mini.pipeline.training as training

    def broken(*args, **kwargs):
        raise KeyError("an internal bug")

    monkeypatch.setattr(training, "train", broken)
    config = tmp_path / "run.json"
    config.write_text('{"model": {"channels": 8, "encoder_widths": [6, 7], "key_dim": 5, "temporal_heads": 2}, '
                      '"train": {"steps": 1}}')
    with pytest.raises(KeyError, match="an internal bug"):  # not hidden behind exit 2
        cli(["train", "--config", str(config), "--out", str(tmp_path / "run"), "--quiet"])
    config.write_text('{"model": {}, "train": {"stepz": 1}}')
    code = cli(["train", "--config", str(config), "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "stepz" in err and str(config) in err
