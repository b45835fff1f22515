"""A study: does counting a turn by its angle (`deformation_weight`) straighten the arms' twist?

benchmarks/where_errors.md found the human's face-normal error in its arms: each arm segment
turned 17-21 degrees from the truth with the best setting, most of it a twist about the bone,
which PMD hardly sees (an arm is about 4 cm thick). `losses.edge_vector_loss` counts every
face edge's error as a vector over its length squared, a turn by its angle. Three fine-tunes
of the shipped lart_small with its own recipe (explore_mild 0.75, nine targets in ten posed,
lr 1e-4 with both drops), fresh samples (seed 34), 2,000 steps x 4, three side by side on
the 2-core EPYC at one thread each, differing only in deformation_weight: 0 (the control), 3e-3
and 1e-2 (the term about 0.3 and 1 times the reconstruction term at the start; both weights
fixed before the runs). Configs and logs beside this file, in deformation_loss/.

Scored on the seen split's samples of seed 1 (not the release's; the unseen split is not
looked at): 128 at 1,200 target vertices (PMD with its 95% bootstrap interval, the paired
gain over the control, face normals, edge distortion), 24 at 6,890 (PMD, normals), and 32 at
1,200 rigidly refined (PMD, normals, and the arm segments' turn and twist as in
where_errors.py). The rule, fixed before the runs ended: a weight is worth a full fine-tune
and release if its plain PMD at 1,200 is not worse than the control's (the paired interval
holds 0 or lies above it) and its refined normals are lower.

What it showed (session 35): no weight passes. The term trades PMD for the plain answer's
local shape: at 1e-2 the plain normals go 14.74 -> 13.44 degrees at 1,200 vertices (18.18 ->
16.77 at 6,890) and the edge distortion 0.124 -> 0.116, but PMD is worse by 0.77 x 1e-4
(paired interval below 0, better on 23 of 128). Once rigidly refined, which already restores
each patch's shape, the normals differ by 0.1 degrees and the arms stay turned 27-28 degrees
(twist 21-22) for every weight: the term does what the refinement does and leaves the twist.
No full fine-tune was run.

Run: python benchmarks/deformation_loss.py RUN_CONTROL RUN_3e-3 RUN_1e-2   (run folders with
last.pt; about 5 min on one core). Writes deformation_loss/README.md.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import edge_distortion, normal_error_deg
from lart_mini.network.losses import pmd
from lart_mini.pipeline.checkpoint import load_model
from lart_mini.pipeline.inference import load_pretrained
from lart_mini.pipeline.rigid import RigidRefiner
# beside this script
from init_mix import score_cells
from where_errors import turn_and_twist

OUT = Path(__file__).with_suffix("") / "README.md"
ARMS = ("left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist")
SAMPLES, SMPL_SAMPLES, RIGID_SAMPLES = 128, 24, 32


@torch.no_grad()
def scores(model, resolution: str, samples: int, rigid: bool = False) -> np.ndarray:
    """(samples, 5): PMD (m^2), normals (deg), edge distortion, arm turn and twist (deg; 0 without rigid)."""
    tmpl = domain("human").template(resolution)
    ds = TripletDataset(TripletConfig(split="seen", target_resolution=resolution, length=samples, seed=1))
    rows = []
    for i in range(samples):
        t = ds.triplet(i)
        it = TripletDataset.tensors(t)
        gt, f = it["ground_truth"], it["target_faces"]
        out = model(it["driving"][None], it["target"][None])[0]
        turns = (0.0, 0.0)
        if rigid:
            out = RigidRefiner(it["target"], f)(out)
            joint = tmpl.weights[t.target_perm].argmax(1)
            turns = np.mean([turn_and_twist(o[m], g[m]) for o, g in zip(out.double().numpy(), gt.double().numpy())
                             for m in (joint == tmpl.skeleton.names.index(j) for j in ARMS)], axis=0)
        rows.append((pmd(out, gt).item(), normal_error_deg(out, gt, f).mean().item(),
                     edge_distortion(out, gt, f).mean().item(), *turns))
    return np.array(rows)


def main(runs: list[str]) -> None:
    torch.set_num_threads(1)
    start = time.time()
    models = {"lart_small (the start)": load_pretrained("lart_small")}
    for label, run in zip(("control (weight 0)", "weight 3e-3", "weight 1e-2"), runs):
        models[label] = load_model(Path(run) / "last.pt")[0].eval()
    got = {label: (scores(m, "small", SAMPLES), scores(m, "smpl", SMPL_SAMPLES), scores(m, "small", RIGID_SAMPLES, True))
           for label, m in models.items()}
    control = got["control (weight 0)"]
    plain = [f"| {label} | {score_cells(g[0][:, 0], control[0][:, 0])} {g[0][:, 1].mean():.2f} | {g[0][:, 2].mean():.3f} | "
             f"{g[1][:, 0].mean() * 1e4:.3f} | {g[1][:, 1].mean():.2f} |" for label, g in got.items()]
    refined = [f"| {label} | {g[2][:, 0].mean() * 1e4:.3f} | {g[2][:, 1].mean():.2f} | {g[2][:, 3].mean():.1f} | "
               f"{g[2][:, 4].mean():.1f} |" for label, g in got.items()]
    text = ["# A study: the deformation loss (each edge's error over its length) against the arms' twist", "",
            *[line for part in __doc__.split("\n\n")[1:4] for line in (part, "")],
            f"`python benchmarks/deformation_loss.py {' '.join(runs)}`; torch {torch.__version__}, 1 thread, {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. PMD x 1e-4; gain: the control's PMD minus the model's, per sample.", "",
            f"Plain, {SAMPLES} samples at 1,200 target vertices, then {SMPL_SAMPLES} at 6,890:", "",
            "| model | PMD [95% CI] | gain over the control [95% CI] | samples better | normals (deg) | edge distortion "
            "| PMD at 6,890 | normals at 6,890 |", "|---|---|---|---|---|---|---|---|", *plain, "",
            f"Rigidly refined, {RIGID_SAMPLES} samples at 1,200; the arm segments' turn from the truth and its twist "
            "about the bone (degrees, mean over segments, frames and samples):", "",
            "| model | PMD | normals (deg) | arm turn | of it twist |", "|---|---|---|---|---|", *refined, ""]
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: python benchmarks/deformation_loss.py RUN_CONTROL RUN_3e-3 RUN_1e-2")
    main(sys.argv[1:])
