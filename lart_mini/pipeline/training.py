"""Training: Adam with step milestones and the paper's two phases (sec. 4.2), resumable exactly.

Phase 1 trains on contiguous windows with the reconstruction and edge losses; phase 2 skips
frames between the window's frames and adds the latent metric loss (eq. 3-4): decode
(1 - alpha) Z^1 + alpha Z^T and ask its distances to match the interpolated ground truth's.

Every step's batch is a pure function of (seed, step), and the only other randomness (alpha,
the vertex subset) comes from a generator saved in the checkpoint, so a run stopped at any
checkpoint and resumed ends with the same weights as one that never stopped (on the CPU).

Under ``torchrun`` (WORLD_SIZE > 1) the model is wrapped in DistributedDataParallel (gloo
on the CPU, nccl on GPUs); rank r of W trains on samples (step * W + r) * B ... + B - 1,
its own shard of the procedural data, and only rank 0 writes the log and checkpoints.

Dimensions: B batch, T frames, N1 driving vertices, N2 target vertices, C channels.
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import torch

from lart_mini.meshes.validate import InputError
from lart_mini.network.config import LOSS_FIELDS, LARTConfig
from lart_mini.network.losses import (edge_loss, edge_vector_loss, laplacian_loss, latent_metric_loss, pmd,
                                      reconstruction_loss)
from lart_mini.network.model import LART
from lart_mini.network.vertex_subset import batch_subset, gather_vertices
from .batches import StepBatches, _batch_stream, batch_for_step  # noqa: F401 (batch_for_step: notebook 08 imports it from here)
from .checkpoint import checkpoint_path, config_of, file_sha256, read_checkpoint, save_checkpoint, train_settings_of
from .run_config import TrainConfig, jsonable, pick_device
from .weight_mix import released_model


class _Loss(torch.nn.Module):
    """training_loss as a module's forward, so DistributedDataParallel can wrap it."""

    def __init__(self, model: LART, decode_vertices: int = 0) -> None:
        super().__init__()
        self.model = model
        self.decode_vertices = decode_vertices

    def forward(self, batch: dict, metric: bool, generator: torch.Generator) -> dict:
        return training_loss(self.model, batch, metric, generator, self.decode_vertices)


def _distributed(device_name: str) -> tuple[int, int, torch.device | None, bool]:
    """(rank, world size, device or None, whether we started the process group)."""
    import os

    import torch.distributed as dist

    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1 or not dist.is_available():
        return 0, 1, None, False
    started = not dist.is_initialized()
    cuda = pick_device(device_name).type == "cuda"
    if started:
        dist.init_process_group("nccl" if cuda else "gloo")
    device = None
    if cuda:
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
        torch.cuda.set_device(device)
    return dist.get_rank(), dist.get_world_size(), device, started


def training_loss(model: LART, batch: dict, metric: bool, generator: torch.Generator,
                  decode_vertices: int = 0) -> dict:
    """All loss terms for one batch; "total" is the weighted sum to minimise.

    Args:
        batch: driving (B, T, N1, 3), target (B, N2, 3), ground_truth (B, T, N2, 3),
            target_faces (B, F, 3), on the model's device.
        metric: add the latent metric loss (phase 2; needs T >= 2).
        decode_vertices: S > 0 decodes (and scores) only S target vertices, whole 1-rings
            around random seeds (`vertex_subset`), drawn from `generator`; 0 or S >= N2
            decodes them all.
    """
    cfg = model.config
    driving, target, gt = batch["driving"], batch["target"], batch["ground_truth"]
    model.check_inputs(driving, target, 0)
    faces, complete, index = batch["target_faces"], None, None
    if 0 < decode_vertices < target.shape[1]:
        index, faces, complete = batch_subset(faces, target.shape[1], decode_vertices, generator)  # (B, S), (B, Fs, 3), (B, S)
        gt = gather_vertices(gt, index)                                                          # (B, T, S, 3)
    prepared = model.prepare_target(target, index=index)  # once for both decodes; (B, S, ...) with an index
    z = model.latents(model.encode_frames(driving), prepared)      # (B, T, S, C)
    pred = model.decode(z, target, prepared=prepared, fold=True)    # (B, T, S, 3)
    reference = prepared.xyz                                        # (B, S, 3): the target, where decoded
    terms = {"rec": pmd(pred, gt) if cfg.reconstruction == "centred" else reconstruction_loss(pred, gt),
             "edge": edge_loss(pred, reference, faces)}
    total = terms["rec"] + cfg.edge_weight * terms["edge"]
    if cfg.laplacian_weight > 0:
        terms["laplacian"] = laplacian_loss(pred, gt, faces, complete)
        total = total + cfg.laplacian_weight * terms["laplacian"]
    if cfg.deformation_weight > 0:
        terms["deformation"] = edge_vector_loss(pred, gt, reference, faces)
        total = total + cfg.deformation_weight * terms["deformation"]
    if metric and gt.shape[1] >= 2 and cfg.metric_weight > 0:
        B, S = pred.shape[0], pred.shape[2]
        alpha = torch.rand(B, generator=generator).to(target.device)
        z_mix = (1 - alpha)[:, None, None] * z[:, 0] + alpha[:, None, None] * z[:, -1]   # (B, S, C)
        pred_mix = model.decode(z_mix[:, None], target, prepared=prepared, fold=True)[:, 0]  # (B, S, 3)
        idx = torch.randperm(S, generator=generator)[: cfg.metric_vertices].to(target.device)
        terms["metric"] = latent_metric_loss(pred_mix, gt[:, 0], gt[:, -1], alpha, idx)
        total = total + cfg.metric_weight * terms["metric"]
    terms["total"] = total
    return terms


def train(model_config: LARTConfig, tc: TrainConfig, out: str | Path, resume: bool = False,
          progress: bool = True, data_workers: int = 0) -> Path:
    """Train and write `out`/last.pt (checkpoint) and `out`/log.jsonl (one line per log step).

    With `resume`, continue from `out`/last.pt exactly where it stopped. Without it, an
    existing run in `out` is refused rather than overwritten. `data_workers` > 0 makes the
    batches in that many worker processes while the model trains (the same batches: a speed
    setting, free to change between a run and its resume). Returns the checkpoint path.
    """
    return train_model(model_config, tc, out, resume, progress, data_workers)[1]


def train_lineage(name: str, runs: str | Path = "runs", configs: str | Path | None = None,
                  progress: bool = True) -> Path:
    """Train a packaged run config and, before it, every packaged run it fine-tunes from.

    The runs of `run_config.lineage(name)` are trained oldest first, each into
    `runs`/<its name>, and each fine-tune starts from the run before it instead of the
    shipped file its config names: the whole chain that made a shipped checkpoint, from
    scratch. A run already in `runs` is resumed (a finished one returns at once).

    Args:
        name: a config name in `configs` (default: the package's lart_mini/configs).
        runs: the folder holding one run folder per config.

    Returns:
        The path of the last run's checkpoint, `runs`/`name`/last.pt.
    """
    from .run_config import CONFIGS, lineage, load_run_config

    configs = Path(configs) if configs is not None else CONFIGS
    previous = None
    for run in lineage(name, configs):
        model_config, tc = load_run_config(configs / f"{run}.json")
        if previous is not None:
            tc = replace(tc, init_from=str(previous))
        out = Path(runs) / run
        previous = train(model_config, tc, out, resume=(out / "last.pt").exists(), progress=progress)
        if tc.init_mix > 0:  # what the config shipped, and the next fine-tune started from
            model, payload, _ = released_model(previous)
            previous = save_checkpoint(out / "mixed.pt", model, payload["step"], payload["metrics"],
                                       train_config=payload["train_config"])
    return previous


def train_model(model_config: LARTConfig, tc: TrainConfig, out: str | Path, resume: bool = False,
                progress: bool = True, data_workers: int = 0) -> tuple[LART, Path]:
    """`train`, returning this process's trained model too (each rank's, under torchrun)."""
    from tqdm import tqdm

    out = Path(out)
    ckpt_path, log_path = out / "last.pt", out / "log.jsonl"
    if ckpt_path.exists() and not resume:
        raise FileExistsError(f"{out} already holds a run; pass --resume to continue it, or pick a new --out")
    rank, world, dist_device, started = _distributed(tc.device)
    device = dist_device or pick_device(tc.device)
    torch.manual_seed(tc.seed)  # every rank starts from the same weights
    model = LART(model_config).to(device)
    optim = torch.optim.Adam(model.parameters(), lr=tc.lr)
    sched = torch.optim.lr_scheduler.MultiStepLR(
        optim, milestones=[round(m * tc.steps) for m in tc.milestones], gamma=tc.gamma)
    generator = torch.Generator().manual_seed(tc.seed + 1)
    step, elapsed = 0, 0.0
    # Which file the run started from: a shipped name (init_from "lart_small.pt") is handed to
    # the next model when one ships, and `released_model` must still mix with this one.
    resuming = resume and ckpt_path.exists()
    start_sha = None
    if tc.init_from is not None:
        _load_initial_weights(model, tc.init_from, device)
        if not resuming:
            start_sha = file_sha256(checkpoint_path(tc.init_from))
    if resuming:
        payload = read_checkpoint(ckpt_path, map_location=device)
        saved = jsonable(train_settings_of(payload))  # settings added since the run started: their defaults
        # stop_at only says where the same trajectory ends: a stopped run may be resumed further;
        # init_mix is applied after it, at release
        ours = jsonable(tc)
        for name in ("stop_at", "init_mix"):
            saved.pop(name), ours.pop(name)
        if payload["config"] != model_config.to_dict() or saved != ours:
            raise InputError(f"{ckpt_path} was trained with other settings; resume with the same config")
        model.load_state_dict(payload["model"])
        optim.load_state_dict(payload["optimizer"])
        sched.load_state_dict(payload["scheduler"])
        generator.set_state(payload["generator"])
        step, elapsed = payload["step"], payload["metrics"].get("elapsed_s", 0.0)
        # the digest recorded when the run began, not the file the name holds today (None for
        # runs made before digests were recorded: a guess would claim a start it cannot know)
        start_sha = payload["metrics"].get("init_from_sha256")
        if payload["metrics"].get("world_size", 1) != world:
            raise InputError(f"{ckpt_path} was trained on {payload['metrics'].get('world_size', 1)} processes; "
                             f"resume it on as many (this is {world}), or the data shards would change")
        if rank == 0:
            _truncate_log(log_path, step)
            for stale in out.glob(f"{ckpt_path.name}*.tmp"):  # a write cut short by the kill
                stale.unlink()
    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    last = tc.steps if tc.stop_at is None else tc.stop_at
    source = StepBatches(tc, step, last, rank, world)
    batches = _batch_stream(source, data_workers)
    bar = tqdm(total=last, initial=step, desc="train", unit="step", disable=not progress or rank > 0)
    model.train()
    dtype = next(model.parameters()).dtype
    loss_fn = _Loss(model, tc.decode_vertices)
    if world > 1:
        loss_fn = torch.nn.parallel.DistributedDataParallel(loss_fn, device_ids=[device] if device.type == "cuda" else None)
    while step < last:
        t0 = time.perf_counter()
        in_phase2 = source.in_phase2(step)
        batch = next(batches)  # step's batch
        # in the model's float type: a float64 model (the equivalence tests) gets float64 data
        batch = {k: v.to(device, dtype) if v.is_floating_point() else v.to(device) for k, v in batch.items()}
        terms = loss_fn(batch, in_phase2, generator)
        optim.zero_grad(set_to_none=True)
        terms["total"].backward()
        optim.step()
        sched.step()
        step += 1
        elapsed += time.perf_counter() - t0
        bar.update(1)
        if step % tc.log_every == 0 or step == last:
            values = _mean_over_ranks(terms, world)
            row = {"step": step, "phase": 2 if in_phase2 else 1, "lr": optim.param_groups[0]["lr"],
                   "elapsed_s": round(elapsed, 2), **values}
            if rank == 0:
                with open(log_path, "a") as fh:
                    fh.write(json.dumps(row) + "\n")
            bar.set_postfix(rec=f"{row['rec']:.2e}")
        if rank == 0 and (step % tc.checkpoint_every == 0 or step == last):
            metrics = {"elapsed_s": elapsed, "world_size": world}
            if start_sha is not None:
                metrics["init_from_sha256"] = start_sha
            save_checkpoint(ckpt_path, model, step, metrics,
                            train_config=jsonable(tc), optimizer=optim.state_dict(),
                            scheduler=sched.state_dict(), generator=generator.get_state())
    bar.close()
    if started:
        import torch.distributed as dist

        dist.barrier()  # rank 0's last checkpoint is on disk before anyone returns
        dist.destroy_process_group()
    return model, ckpt_path


def _load_initial_weights(model: LART, path: str | Path, device: torch.device) -> None:
    """Start from a checkpoint's weights (fine-tuning); its network must be this run's.

    The loss settings (`LOSS_FIELDS`) may differ: they shape training, not the network. So may
    `norm_weights`: it holds no parameters, and a fine-tune adapts the weights to the new
    averaging (how hand_small and quadruped_small moved from vertex to density norms).
    """
    payload = read_checkpoint(checkpoint_path(path), map_location=device)
    theirs, ours = config_of(payload).to_dict(), model.config.to_dict()
    for name in (*LOSS_FIELDS, "norm_weights"):
        theirs.pop(name), ours.pop(name)
    if theirs != ours:
        diff = sorted(k for k in ours if theirs[k] != ours[k])
        raise InputError(f"init_from {path} holds a model with another config ({', '.join(diff)} differ); "
                         f"fine-tune with the same model settings")
    model.load_state_dict(payload["model"])


def _mean_over_ranks(terms: dict, world: int) -> dict:
    """Loss terms as floats, averaged over the ranks (each rank's own batch otherwise)."""
    keys = sorted(terms)
    values = torch.stack([terms[k].detach().float() for k in keys])
    if world > 1:
        import torch.distributed as dist

        dist.all_reduce(values)
        values /= world
    return dict(zip(keys, values.tolist()))


def _truncate_log(log_path: Path, step: int) -> None:
    """Drop log lines written after the checkpoint being resumed, so the log has no repeats."""
    if not log_path.exists():
        return
    keep = [line for line in log_path.read_text().splitlines() if line and json.loads(line)["step"] <= step]
    log_path.write_text("".join(line + "\n" for line in keep))
