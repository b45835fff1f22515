"""Mirror averaging (lart_mini.pipeline.mirror): exact symmetry whatever the model, the same
maths in `transfer`, `evaluate` and the CLI, and a clear refusal for the right hand.

In float64 where two paths are compared, so that float rounding cannot hide a difference.
"""
import numpy as np
import pytest
import torch
import trimesh

from data_gen import domain
from helpers import tiny_float64_inputs, tiny_wrapped_model
from lart_mini import denoise, transfer
from lart_mini.cli import main as cli
from lart_mini.meshes.validate import InputError
from lart_mini.network.losses import bbox_centre
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.mirror import MirrorAveraged, mirror, mirror_average


@torch.no_grad()
def test_the_mirror_average_is_exactly_mirror_equivariant_though_the_model_is_not():
    model = tiny_wrapped_model()
    averaged = MirrorAveraged(model)
    driving, target = tiny_float64_inputs()
    plain_gap = (model(mirror(driving), mirror(target)) - mirror(model(driving, target))).abs().max()
    assert plain_gap > 1e-3  # the raw model is not symmetric, so the check below means something
    gap = (averaged(mirror(driving), mirror(target)) - mirror(averaged(driving, target))).abs().max()
    assert gap < 1e-12


@torch.no_grad()
def test_the_mirror_average_follows_the_target_and_its_vertex_order_only():
    model = tiny_wrapped_model()
    averaged = MirrorAveraged(model)
    driving, target = tiny_float64_inputs()
    out = averaged(driving, target)
    # the mirror plane goes through each mesh's own centre: moving the inputs moves the output with the target
    shift_d, shift_t = torch.tensor([0.3, -0.2, 0.1]).double(), torch.tensor([-0.5, 0.4, 0.2]).double()
    assert torch.allclose(averaged(driving + shift_d, target + shift_t), out + shift_t, atol=1e-12)
    perm = torch.randperm(target.shape[1])
    assert torch.allclose(averaged(driving, target[:, perm]), out[:, :, perm], atol=1e-12)


@torch.no_grad()
def test_transfer_with_mirror_is_the_mirror_average_of_transfer():
    model = tiny_wrapped_model()
    driving, target = tiny_float64_inputs(frames=7)
    out = transfer(model, driving, target, mirror=True)
    expected = (transfer(model, driving, target) + mirror(transfer(model, mirror(driving), mirror(target)))) / 2
    assert torch.allclose(out, expected, atol=1e-12)
    short = driving[:, :3]  # one window: exactly the wrapped model on the centred inputs
    centred = mirror_average(model, short, target) - bbox_centre(target)[:, None]  # transfer's output is centred
    assert torch.allclose(transfer(model, short, target, mirror=True), centred, atol=1e-12)
    assert not torch.allclose(out, transfer(model, driving, target), atol=1e-6)
    assert torch.allclose(denoise(model, driving[0], target[0], mirror=True), out[0], atol=1e-12)


@pytest.mark.parametrize("name, symmetric", [("human", True), ("quadruped", True), ("hand", False)])
def test_the_symmetry_flag_matches_the_template_surface(name, symmetric):
    # A mirrored vertex of a symmetric body lies on the body's surface (up to the facets'
    # chord error of a 1,200-vertex mesh); the right hand's lies off it.
    dom = domain(name)
    assert dom.mirror_symmetric is symmetric
    t = dom.template("small")
    v, f = np.asarray(t.vertices), np.asarray(t.faces)
    v = v - (v.max(0) + v.min(0)) / 2
    off = np.abs(trimesh.proximity.signed_distance(trimesh.Trimesh(v, f, process=False), v * [-1, 1, 1]))
    size = np.ptp(v, axis=0).max()
    assert bool(off.mean() < 0.002 * size) is symmetric, (off.mean(), size)


def test_evaluate_with_mirror_scores_the_average_and_refuses_the_hand():
    model = tiny_wrapped_model().float()
    plain = evaluate(model, "seen", samples=2, batch_size=2)
    averaged = evaluate(model, "seen", samples=2, batch_size=2, mirror=True)
    assert averaged["no_motion_pmd"] == plain["no_motion_pmd"] and averaged["pmd"] != plain["pmd"]
    with pytest.raises(InputError, match="symmetric"):
        evaluate(model, "seen", samples=2, domain="hand", mirror=True)


def test_cli_transfer_mirror_writes_a_result_and_refuses_the_hand_before_writing(tmp_path, capsys):
    t = domain("human").template("small")
    trimesh.Trimesh(np.asarray(t.vertices), np.asarray(t.faces), process=False).export(tmp_path / "me.obj")
    assert cli(["transfer", "--motion", "wave", "--frames", "2", "--target", str(tmp_path / "me.obj"),
                "--out", str(tmp_path / "me.glb"), "--mirror"]) == 0
    assert trimesh.load(tmp_path / "me.glb").metadata["frames"] == 2
    assert cli(["transfer", "--domain", "hand", "--motion", "grasp", "--frames", "2", "--target",
                str(tmp_path / "me.obj"), "--out", str(tmp_path / "hand.glb"), "--mirror"]) == 2
    assert "symmetric" in capsys.readouterr().err and not (tmp_path / "hand.glb").exists()
