"""Where the two unmet targets' error lies: the human's face normals at 6,890 vertices, the quadruped's head turn.

Two targets of the release evaluation stay unmet: the face-normal error onto the 6,890-vertex
human (9.04 degrees with the best setting, against 8; 7.67 at 1,200) and the quadruped's
head_turn family (0.54 of no motion, against 0.3). This splits each by body region, a vertex
belonging to the joint with its largest skinning weight (data_gen's templates), a face to
the joint most of its three vertices belong to. It reports; it chooses nothing.

- `--human`: the shipped lart_small and rest driver with the best setting (`--via-rest --rigid
  --drive-correct --mirror`) on the release evaluation's seen samples (seed 0), 32 at each
  resolution: per region the share of faces and of surface area, the mean normal error and
  the share of PMD. Beside the mean over faces (the release's figure), the mean over the
  surface (each face weighted by its area). Each arm and leg segment's turn away from the
  truth, and how much of it is a twist about the segment's own axis. Then, on 8 seed-1
  samples per resolution, the rigid refinement's rounds (20, the package's, against 160: the
  alternation run near its minimum).
- `--quadruped`: the shipped quadruped_small, plain, on the release evaluation's samples (seed
  0, 128 per split): per family, PMD split into the neck and head's vertices' part and the
  rest's, against no motion's. PMD centres each mesh on its bounding box, so a head left
  unturned also shifts the whole body: the rest's part holds that shift. Then, on 48
  exploring motions of the training distribution (the shipped config's explore_mild 0.75,
  training identities, seed 99), each region's own shape error (its vertices centred on
  their mean) over no motion's: how much of a region's turn the model reproduces where it
  was trained.

Run: python benchmarks/where_errors.py --human | --quadruped [THREADS]   (about 12 and 1 min on
a 2-core EPYC); each appends its section to where_errors.md.
"""
from __future__ import annotations

import sys
import time
from unittest import mock
from pathlib import Path

import numpy as np
import torch

from data_gen.dataset import TripletConfig, TripletDataset
from data_gen.domains import domain
from lart_mini.bench.transfer_speed import cpu_model
from lart_mini.meshes.surface import face_normals, normal_error_deg
from lart_mini.network.losses import centre, pmd
from lart_mini.pipeline.inference import load_pretrained, transfer
from lart_mini.pipeline.rigid import ANCHORS, ITERATIONS, WEIGHT, RigidRefiner, nearest_rotations
from lart_mini.pipeline.twist import twist_angles
from lart_mini.pipeline.via_rest import REST_DRIVER
# beside this script
from explore_mild import BEST
from mirror_best import vertices
from release_pairs import append as append_lines

OUT = Path(__file__).with_suffix(".md")
HUMAN_REGIONS = {"hands": ("left_wrist", "right_wrist"), "forearms": ("left_elbow", "right_elbow"),
                 "upper arms": ("left_shoulder", "right_shoulder"), "head and neck": ("head", "neck"),
                 "feet": ("left_ankle", "right_ankle", "left_foot", "right_foot"),
                 "legs": ("left_hip", "right_hip", "left_knee", "right_knee")}  # the rest: torso
#: Segments whose turn is split into twist and the rest: a vertex's segment is its strongest joint.
HUMAN_SEGMENTS = ("left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist",
                  "left_knee", "right_knee", "head")
QUADRUPED_REGIONS = {"head and neck": ("neck1", "neck2", "head"), "head": ("head",), "tail": ("tail1", "tail2", "tail3"),
                     "torso": ("pelvis", "spine", "chest"),
                     "a front leg": ("left_shoulder", "left_elbow", "left_wrist", "left_front_paw"),
                     "a hind leg": ("left_hip", "left_knee", "left_hock", "left_hind_paw")}


def regions(joint: torch.Tensor, names: tuple[str, ...], table: dict) -> dict[str, torch.Tensor]:
    """Region name -> boolean mask over `joint` (a joint index per vertex or per face); every
    element in no region of `table` is the torso (unless `table` names one)."""
    index = {name: i for i, name in enumerate(names)}
    masks = {name: torch.isin(joint, torch.tensor([index[j] for j in joints])) for name, joints in table.items()}
    if "torso" not in masks:
        masks["torso"] = ~torch.stack(list(masks.values())).any(0)
    return masks


def joints_of(tmpl, perm: np.ndarray, faces: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Each vertex's strongest joint (N,), and each face's, the one most of its vertices have (F,);
    `perm` is the sample's vertex order (shuffled[k] = template[perm[k]])."""
    vertex = torch.as_tensor(tmpl.weights[perm].argmax(1))
    return vertex, torch.mode(vertex[faces], dim=1).values


def angles(pred: torch.Tensor, gt: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """(T, F) degrees between predicted and true face normals (as `normal_error_deg`, per face)."""
    a, b = face_normals(pred, faces), face_normals(gt, faces)
    return torch.rad2deg(torch.atan2(torch.linalg.cross(a, b, dim=-1).norm(dim=-1), (a * b).sum(-1)))


def segment_rotation(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """(3, 3): the rotation that best turns src (n, 3) onto dst (n, 3), both centred on their means (Kabsch)."""
    s, d = src - src.mean(0), dst - dst.mean(0)
    return nearest_rotations((s.T @ d)[None])[0]


def turn_and_twist(pred: np.ndarray, gt: np.ndarray) -> tuple[float, float]:
    """Degrees: the rotation that best turns a segment's true vertices (n, 3) onto its answer's
    (`segment_rotation`), and its twist, the part about the segment's long axis (its first
    principal axis; `twist.twist_angles`, whose sign the axis's arbitrary sign decides: unsigned here)."""
    r = segment_rotation(gt, pred)
    axis = np.linalg.svd(gt - gt.mean(0), full_matrices=False)[2][0]
    turn = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
    return float(turn), float(np.degrees(abs(twist_angles(r, axis))))


def face_areas(xyz: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """(F,) m^2."""
    a, b, c = (xyz[faces[:, i]] for i in range(3))
    return torch.linalg.cross(b - a, c - a).norm(dim=-1) / 2


def human(threads: int, samples: int = 32, round_samples: int = 8) -> None:
    torch.set_num_threads(threads)
    start = time.time()
    model, driver = load_pretrained("lart_small"), load_pretrained(REST_DRIVER)
    dom = domain("human")

    def best(it):
        return transfer(model, it["driving"], it["target"], rest_driver=driver, target_faces=it["target_faces"],
                        driving_faces=it["driving_faces"], **BEST)

    columns, summary, turns = {}, [], {}
    noise = torch.Generator().manual_seed(0)
    for res in ("small", "smpl"):
        tmpl = dom.template(res)
        ds = TripletDataset(TripletConfig(split="seen", target_resolution=res, length=samples))
        faces_n, area, error, pmd_part = {}, {}, {}, {}
        by_face, by_area, squared = [], [], []
        for i in range(samples):
            t = ds.triplet(i)
            it = TripletDataset.tensors(t)
            out, gt, f = best(it), it["ground_truth"], it["target_faces"]
            ang = angles(out, gt, f).mean(0)  # (F,)
            share = face_areas(it["target"], f)
            share = share / share.sum()
            d2 = ((centre(out) - centre(gt)) ** 2).mean(-1).mean(0)  # (N,): PMD's terms
            by_face.append(ang.mean().item())
            by_area.append((ang * share).sum().item())
            squared.append(d2.mean().item())
            vertex, face = joints_of(tmpl, t.target_perm, f)
            for name, m in regions(face, tmpl.skeleton.names, HUMAN_REGIONS).items():
                faces_n[name] = faces_n.get(name, 0) + m.float().mean().item() / samples
                area[name] = area.get(name, 0) + share[m].sum().item() / samples
                error.setdefault(name, []).append(ang[m])
            for name, m in regions(vertex, tmpl.skeleton.names, HUMAN_REGIONS).items():
                pmd_part[name] = pmd_part.get(name, 0) + d2[m].sum().item() / d2.sum().item() / samples
            if res == "small":
                with torch.no_grad():
                    plain = model(it["driving"][None], it["target"][None])[0]
                # the truth with white noise as large as the plain answer's error, refined: the
                # refinement's own share of a turn
                size = (centre(plain) - centre(gt)).pow(2).mean().sqrt()
                noisy = RigidRefiner(it["target"], f)(gt + size * torch.randn(gt.shape, generator=noise))
                for kind, answer in (("best", out), ("plain", plain), ("noisy truth", noisy)):
                    for joint in HUMAN_SEGMENTS:
                        m = (vertex == tmpl.skeleton.names.index(joint)).numpy()
                        turns.setdefault(joint, {}).setdefault(kind, []).extend(
                            turn_and_twist(o[m], g[m]) for o, g in zip(answer.double().numpy(), gt.double().numpy()))
        columns[res] = {name: (faces_n[name], area[name], torch.cat(error[name]).mean().item(), pmd_part[name])
                        for name in faces_n}
        summary.append(f"- {vertices(res)} target vertices: PMD {np.mean(squared) * 1e4:.2f}, face normals {np.mean(by_face):.2f} "
                       f"degrees as a mean over faces (the release's figure), {np.mean(by_area):.2f} over the surface "
                       "(each face weighted by its area).")
    rows = [f"| {name} | " + " | ".join(f"{c[name][0]:.1%} | {c[name][1]:.1%} | {c[name][2]:.1f} | {c[name][3]:.1%}"
                                        for c in columns.values()) + " |" for name in columns["small"]]
    segment_rows = [f"| {joint} | " + " | ".join(f"{np.mean(v, axis=0)[0]:.1f} ({np.median(v, axis=0)[0]:.1f}) | "
                                                 f"{np.mean(v, axis=0)[1]:.1f} ({np.median(v, axis=0)[1]:.1f})"
                                                 for v in kinds.values()) + " |" for joint, kinds in turns.items()]
    rounds = []
    for res in ("small", "smpl"):
        ds = TripletDataset(TripletConfig(split="seen", target_resolution=res, length=round_samples, seed=1))
        for n in (ITERATIONS, 8 * ITERATIONS):
            scores = []
            # every refiner the best setting builds (via rest's and the answer's) runs n rounds
            with mock.patch.object(RigidRefiner.__init__, "__defaults__", (WEIGHT, n, ANCHORS)):
                for k in range(round_samples):
                    it = ds[k]
                    out = best(it)
                    scores.append((pmd(out, it["ground_truth"]).item(),
                                   normal_error_deg(out, it["ground_truth"], it["target_faces"]).mean().item()))
            a = np.mean(scores, axis=0)
            label = f"{n} (the package's)" if n == ITERATIONS else str(n)
            rounds.append(f"| {vertices(res)} | {label} | {a[0] * 1e4:.3f} | {a[1]:.2f} |")
    text = ["## The human's face normals by region", "",
            f"`python benchmarks/where_errors.py --human`; torch {torch.__version__}, {threads} threads, {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. The shipped lart_small and rest driver, "
            f"`--via-rest --rigid --drive-correct --mirror`, {samples} seen samples of the release evaluation (seed 0) "
            "at each resolution. A region's share of the faces and of the surface, its mean normal error (degrees) and "
            "its share of PMD (of the squared distances summed over its vertices).", "", *summary, "",
            "| region | faces at 1,200 | area | normals | PMD | faces at 6,890 | area | normals | PMD |",
            "|---|---|---|---|---|---|---|---|---|", *rows, "",
            "Each segment's turn away from the truth (its vertices centred; Kabsch) and the part of it that is a "
            "twist about the segment's own long axis, degrees, mean (median) over the frames of the same samples "
            "at 1,200 vertices; a segment is the vertices whose strongest joint it is (the shoulder's: the upper "
            "arm). No seen or unseen family twists a shoulder (data_gen/COVERAGE.md): the true twist is the one "
            "flexion and abduction make. Beside the best setting's answer: the plain model's (no option, not "
            "refined), and the truth with white noise of the plain answer's own size added, then refined (what the "
            "refinement alone would turn).", "",
            "| segment | best: turn | of it twist | plain: turn | of it twist | noisy truth, refined: turn | of it twist |",
            "|---|---|---|---|---|---|---|", *segment_rows, "",
            f"The rigid refinement run nearer its minimum: every refiner of the same setting with 20 rounds (the "
            f"package's) and 160, {round_samples} seen samples of seed 1 at each resolution.", "",
            "| target vertices | rounds | PMD | normals |", "|---|---|---|---|", *rounds, ""]
    append(text)


def local_error(pred: torch.Tensor, gt: torch.Tensor) -> float:
    """Mean squared distance (m^2, per coordinate) of two (T, n, 3) point sets, each centred on its own mean."""
    return (((pred - pred.mean(-2, keepdim=True)) - (gt - gt.mean(-2, keepdim=True))) ** 2).mean().item()


def quadruped(threads: int, samples: int = 128, explore_samples: int = 48) -> None:
    torch.set_num_threads(threads)
    start = time.time()
    model = load_pretrained("quadruped_small")
    tmpl = domain("quadruped").template("small")
    head = {"head and neck": QUADRUPED_REGIONS["head and neck"]}
    rows = []
    for split in ("seen", "unseen"):
        ds = TripletDataset(TripletConfig(split=split, domain="quadruped", length=samples))
        got = {}
        for i in range(samples):
            t = ds.triplet(i)
            it = TripletDataset.tensors(t)
            with torch.no_grad():
                out = model(it["driving"][None], it["target"][None])[0]
            gt = centre(it["ground_truth"])
            d2 = ((centre(out) - gt) ** 2).mean(-1).mean(0)  # (N,)
            still = ((centre(it["target"]) - gt) ** 2).mean(-1).mean(0)
            m = regions(joints_of(tmpl, t.target_perm, it["target_faces"])[0], tmpl.skeleton.names, head)["head and neck"]
            got.setdefault(t.info["family"], []).append(
                [x.item() for x in (d2.mean(), d2[m].sum() / len(d2), still.mean(), still[m].sum() / len(d2))])
        for family, v in got.items():
            a = np.mean(v, axis=0) * 1e4
            rows.append(f"| {split}: {family} | {len(v)} | {a[0]:.2f} | {a[1]:.2f} | {a[0] - a[1]:.2f} | {a[2]:.2f} | "
                        f"{a[3]:.2f} | {a[2] - a[3]:.2f} | {a[1] / a[3]:.2f} |")
    config = TripletConfig(split="train", domain="quadruped", seed=99, length=explore_samples, explore_prob=1.0,
                           explore_mild=0.75, target_rest_prob=0.5)
    ds, local = TripletDataset(config), {}
    for i in range(explore_samples):
        t = ds.triplet(i)
        it = TripletDataset.tensors(t)
        with torch.no_grad():
            out = model(it["driving"][None], it["target"][None])[0]
        gt, still = it["ground_truth"], it["target"][None].expand_as(it["ground_truth"])
        vertex = joints_of(tmpl, t.target_perm, it["target_faces"])[0]
        for name, m in regions(vertex, tmpl.skeleton.names, QUADRUPED_REGIONS).items():
            local.setdefault(name, []).append((local_error(out[:, m], gt[:, m]), local_error(still[:, m], gt[:, m])))
    local_rows = [f"| {name} | {np.mean(v, axis=0)[0] * 1e4:.2f} | {np.mean(v, axis=0)[1] * 1e4:.2f} | "
                  f"{np.mean(v, axis=0)[0] / np.mean(v, axis=0)[1]:.2f} |" for name, v in local.items()]
    text = ["## The quadruped's head", "",
            f"`python benchmarks/where_errors.py --quadruped`; torch {torch.__version__}, {threads} threads, {cpu_model()}, "
            f"{(time.time() - start) / 60:.1f} min. The shipped quadruped_small, plain, the release evaluation's samples "
            f"(seed 0, {samples} a split). PMD x 1e-4 split into the part of the neck and head's vertices "
            f"({', '.join(QUADRUPED_REGIONS['head and neck'])}) and the rest's, the model's and no motion's; the last column is the "
            "model's head-and-neck part over no motion's.", "",
            "| split: family | samples | PMD | head and neck | rest | no motion | head and neck | rest | head and neck, model / no motion |",
            "|---|---|---|---|---|---|---|---|---|", *rows, "",
            f"Each region's own shape error (its vertices centred on their mean, x 1e-4) on {explore_samples} exploring "
            "motions of the training distribution (explore_mild 0.75 as the shipped config, training identities, "
            "targets at rest half the time, seed 99), against no motion's: what share of a region's own turning the model "
            "misses where it was trained.", "",
            "| region | model | no motion | model / no motion |", "|---|---|---|---|", *local_rows, ""]
    append(text)


def append(text: list[str]) -> None:
    head = [] if OUT.exists() else ["# Where the error lies: the human's face normals, the quadruped's head", "",
                                    "`benchmarks/where_errors.py` (its docstring says what each part measures). "
                                    "It reports; nothing is chosen on it.", ""]
    append_lines(OUT, head + text)


if __name__ == "__main__":
    parts = {"--human": human, "--quadruped": quadruped}
    if len(sys.argv) not in (2, 3) or sys.argv[1] not in parts:
        sys.exit("usage: python benchmarks/where_errors.py --human | --quadruped [THREADS]")
    parts[sys.argv[1]](int(sys.argv[2]) if len(sys.argv) == 3 else 2)
