"""Surface weights: instance-norm statistics are surface integrals, so meshing density does not
decide the features (and vertex order still does not matter)."""
import pytest
import torch

from data_gen import TripletConfig, make_triplet
from data_gen.variants import variant_triplet
from lart_mini import LART, LARTConfig
from lart_mini.pipeline.checkpoint import load_model, save_checkpoint
from lart_mini.network.density import surface_weights, vertex_areas
from lart_mini.network.encoder import vertex_instance_norm

from helpers import TINY

CONFIG = TripletConfig(split="seen")


@pytest.fixture(scope="module")
def bodies():
    return make_triplet(CONFIG, 0), variant_triplet(CONFIG, 0, "subdivided_extremities")


def test_uniform_weights_give_the_plain_instance_norm():
    x = torch.randn(2, 3, 11, 5, dtype=torch.float64)
    w = torch.full((2, 3, 11, 1), 1 / 11, dtype=torch.float64)
    torch.testing.assert_close(vertex_instance_norm(x, weights=w), vertex_instance_norm(x))
    # and a weighted norm is what its definition says (naive reference)
    w = torch.rand(2, 3, 11, 1, dtype=torch.float64)
    w = w / w.sum(-2, keepdim=True)
    mean = (w * x).sum(-2, keepdim=True)
    var = (w * (x - mean) ** 2).sum(-2, keepdim=True)
    torch.testing.assert_close(vertex_instance_norm(x, weights=w), (x - mean) / torch.sqrt(var + 1e-5))


def test_surface_weights_are_a_normalised_order_free_scale_free_measure(bodies):
    x = torch.tensor(bodies[0].target)
    w = surface_weights(x)
    assert w.shape == (len(x), 1) and (w > 0).all()
    torch.testing.assert_close(w.sum(), torch.tensor(1.0, dtype=w.dtype))
    perm = torch.randperm(len(x))
    torch.testing.assert_close(surface_weights(x[perm]), w[perm])
    torch.testing.assert_close(surface_weights(2.5 * x + 1.0), w)
    assert surface_weights(torch.zeros(1, 3)).item() == 1.0  # one point: all of the surface


def test_surface_weights_integrate_like_vertex_areas_on_a_non_uniform_mesh(bodies):
    """A surface mean of a smooth function (height squared) is the same on the original and on
    the locally densified mesh with weights, and not with plain vertex averages."""
    base, dense = bodies
    f = lambda v: v[:, 1] ** 2  # noqa: E731
    exact = [float((vertex_areas(torch.tensor(t.target), torch.tensor(t.target_faces))[:, 0]
                    * f(torch.tensor(t.target))).sum()) for t in (base, dense)]
    assert exact[1] == pytest.approx(exact[0], rel=0.02)  # the same surface
    weighted = [float((surface_weights(torch.tensor(t.target))[:, 0] * f(torch.tensor(t.target))).sum())
                for t in (base, dense)]
    plain = [float(f(torch.tensor(t.target)).mean()) for t in (base, dense)]
    assert weighted[1] == pytest.approx(exact[0], rel=0.1)
    assert abs(plain[1] / plain[0] - 1) > 3 * abs(weighted[1] / weighted[0] - 1)


def _random_model(norm_weights, seed):
    torch.manual_seed(seed)
    model = LART(LARTConfig(**TINY, norm_weights=norm_weights)).eval()
    with torch.no_grad():  # leave the identity start: attention on, SPAdaIN modulations non-zero
        model.attention.gamma.fill_(0.5)
        for p in model.decoder.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return model


@torch.no_grad()
def test_a_locally_densified_target_barely_changes_the_output_on_its_original_vertices(bodies):
    base, dense = bodies
    n = dense.info["n_original"]
    driving = torch.tensor(base.driving, dtype=torch.float32)[None]
    target = torch.tensor(base.target, dtype=torch.float32)[None]
    change = {}
    for norm in ("vertex", "density"):
        model = _random_model(norm, seed=1)
        out = model(driving, target)
        moved = (out - target[:, None]).norm(dim=-1).mean()
        out_dense = model(driving, torch.tensor(dense.target, dtype=torch.float32)[None])[:, :, :n]
        change[norm] = float((out_dense - out).norm(dim=-1).mean() / moved)
    # measured with this seed: vertex 0.43, density 0.024
    assert change["density"] < 0.05 and change["density"] < change["vertex"] / 5, change


def test_density_model_is_still_permutation_equivariant(bodies):
    base = bodies[0]
    model = _random_model("density", seed=2)
    driving = torch.tensor(base.driving, dtype=torch.float32)[None]
    target = torch.tensor(base.target, dtype=torch.float32)[None]
    perm = torch.randperm(target.shape[1])
    with torch.no_grad():
        torch.testing.assert_close(model(driving, target[:, perm]), model(driving, target)[:, :, perm],
                                   rtol=1e-4, atol=1e-5)


def test_checkpoints_from_before_the_flag_load_with_vertex_averages(tmp_path):
    model = LART(LARTConfig(**TINY, norm_weights="vertex"))
    path = save_checkpoint(tmp_path / "old.pt", model)
    payload = torch.load(path, weights_only=True)
    del payload["config"]["norm_weights"]  # as written before norm_weights existed
    torch.save(payload, path)
    assert load_model(path)[0].config.norm_weights == "vertex"
    assert LARTConfig().norm_weights == "density"
    with pytest.raises(ValueError, match="norm_weights"):
        LARTConfig(norm_weights="area")
