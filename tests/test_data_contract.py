"""The central data contract, and a golden record of samples that proves refactors keep them.

Ground truth is exactly the target's shape posed with the driving motion (and the driving
sequence exactly the driving shape posed with it), both centred and in the sample's vertex
order: rebuilt here from the sample's own `info`, for every domain and split.

The golden record (tests/golden_triplets.npz) holds every 25th vertex (and face) of a few samples per
domain and split, float64, written by `python tests/test_data_contract.py --write`. Moving
code must leave them where they are; the tolerance (1e-9 m) is far below any change of
meaning and above the last-bit differences of BLAS kernels between CPUs.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from data_gen import domain
from data_gen.dataset import TripletConfig, centre, make_triplet
from data_gen.motions import frame_times

GOLDEN = Path(__file__).with_name("golden_triplets.npz")
CASES = [(d, s, i) for d in ("human", "hand", "quadruped") for s in ("train", "seen", "unseen") for i in (0, 1)]
EVERY = 25


def _shape_class(name):
    if name == "human":
        from data_gen.bodies.human import Shape
        return Shape
    if name == "hand":
        from data_gen.bodies.hand import HandShape
        return HandShape
    from data_gen.bodies.quadruped import QuadrupedShape
    return QuadrupedShape


@pytest.mark.parametrize("name", ["human", "hand", "quadruped"])
@pytest.mark.parametrize("split", ["train", "seen", "unseen"])
def test_ground_truth_is_the_target_shape_posed_with_the_driving_motion(name, split):
    dom = domain(name)
    config = TripletConfig(split=split, domain=name, frames=3, frame_step=2)
    for index in range(2):
        t = make_triplet(config, index)
        motion = dom.motion(t.info["family"], t.info["params"])
        times = frame_times(config.frames, t.info["start"], config.frame_step)
        template = dom.template("small")
        for shape_key, perm, got in (("target_shape", t.target_perm, t.ground_truth),
                                     ("driving_shape", t.driving_perm, t.driving)):
            shape = _shape_class(name)(**t.info[shape_key])
            expected = centre(dom.pose(template, shape, motion, times))[:, perm]
            np.testing.assert_array_equal(got, expected)
        # the faces follow the shuffle: the same triangles as the template's
        faces = {tuple(sorted(f)) for f in t.target_perm[t.target_faces].tolist()}
        assert faces == {tuple(sorted(f)) for f in template.faces.tolist()}


def _record():
    out = {}
    for name, split, index in CASES:
        t = make_triplet(TripletConfig(split=split, domain=name, frames=3, explore_prob=0.5 if split == "train" else 0.0),
                         index)
        key = f"{name}_{split}_{index}"
        out[key + "_driving"] = t.driving[:, ::EVERY].astype(np.float64)
        out[key + "_target"] = t.target[::EVERY].astype(np.float64)
        out[key + "_ground_truth"] = t.ground_truth[:, ::EVERY].astype(np.float64)
        out[key + "_target_faces"] = t.target_faces[::EVERY]
    return out


def test_samples_match_the_golden_record():
    golden = np.load(GOLDEN)
    now = _record()
    assert sorted(golden.files) == sorted(now)
    for key in golden.files:
        if key.endswith("_faces"):
            np.testing.assert_array_equal(now[key], golden[key], err_msg=key)
        else:
            np.testing.assert_allclose(now[key], golden[key], rtol=0, atol=1e-9, err_msg=key)


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    np.savez_compressed(GOLDEN, **_record())
    print(f"wrote {GOLDEN}")
