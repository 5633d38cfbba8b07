"""The training loop every model of the project shares: L = L_model + gamma * L_slam on a schedule.

A model plugs in through a `TrainTask` (see `diffslam.train`): its module, its batches for an epoch
(contiguous-scan windows on SLAM epochs) and its loss terms for a batch. `fit` owns the rest: the
schedule (warm-up, then the SLAM loss every k-th epoch), the optimiser and StepLR, per-epoch seeding,
an atomic checkpoint after every epoch, `resume`, per-epoch curves CSV and a tqdm bar.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import pandas as pd
import torch
from torch import nn
from tqdm import tqdm

from diffslam import precision
from diffslam.config.training import TrainingParams
from diffslam.train import checkpoint, distributed
from diffslam.train.curves import curves_frame, write_curves
from diffslam.train.schedule import build_optimiser, is_slam_epoch, slam_epochs
from diffslam.train.seeding import derive_seed, seed_everything

log = logging.getLogger(__name__)


class TrainTask(Protocol):
    """What `fit` needs from a model's task.

    model:   the module to optimise and checkpoint (already on its device).
    batches: the batches of one epoch, in order, drawn with `generator` (a seeded CPU torch.Generator);
             with slam=True they must be windows of contiguous scans for the SLAM loss.
    losses:  scalar loss terms of one batch: "model" (L_model) always, "slam" (L_slam) when slam=True,
             any other keys are logged parts (e.g. "smoothl1"); only "model" and "slam" enter the total.
    """

    model: nn.Module

    def batches(self, slam: bool, generator: torch.Generator) -> Iterable[Any]: ...

    def losses(self, batch: Any, slam: bool) -> dict[str, torch.Tensor]: ...


@dataclass
class FitResult:
    """A finished run: its folder (checkpoint.pt, model.pt) and per-epoch curves."""

    out_dir: Path
    curves: pd.DataFrame


def _run_identity(training: TrainingParams, seed: int, use_slam: bool) -> dict:
    return {"seed": seed, "use_slam": use_slam, "training": training.model_dump()}


def train_epoch(task: TrainTask, optimiser: torch.optim.Optimizer, training: TrainingParams, slam: bool,
                generator: torch.Generator, bar: tqdm | None = None, *,
                dist_ctx: distributed.DistContext | None = None, losses: Callable | None = None,
                mixed_precision: bool = False) -> dict:
    """One pass over the task's batches with optimiser steps; returns the epoch's mean loss terms
    (`loss_<term>`) and counts (`batches`, `skipped`). `bar` (optional) shows the running loss.

    Under torch.distributed (`dist_ctx` active) this rank trains on its share of the batches
    (`distributed.RankBatchSampler`), `losses` is the DDP-wrapped loss (default `task.losses`), the skip
    of a non-finite batch is decided on all ranks together and the returned means are over all ranks.
    `mixed_precision`: bfloat16 autocast of the loss computation on CUDA (`diffslam.precision`)."""
    ctx = dist_ctx or distributed.DistContext()
    losses = losses or task.losses
    device = next(task.model.parameters()).device
    task.model.train()
    sums: dict[str, float] = {}
    batches = skipped = 0
    rank_batches = distributed.RankBatchSampler(ctx)(task.batches(slam, generator))
    distributed.seed_rank(generator.initial_seed(), ctx)
    for batch in rank_batches:
        with precision.autocast(device, mixed_precision):
            terms = losses(batch, slam)
        total = terms["model"] + (training.gamma * terms["slam"] if slam else 0.0)
        batches += 1
        if not distributed.all_finite(total, ctx):
            skipped += 1
            if not torch.isfinite(total):  # under DDP: the rank(s) where it is non-finite say so
                values = {k: float(v.detach()) for k, v in terms.items()}
                log.warning("non-finite loss in a batch (%s); batch skipped", values)
            distributed.release_skipped(total, ctx)
            continue
        optimiser.zero_grad(set_to_none=True)
        total.backward()
        if training.optimiser.grad_clip is not None:
            nn.utils.clip_grad_norm_(task.model.parameters(), training.optimiser.grad_clip)
        optimiser.step()
        for key, value in {"total": total, **terms}.items():
            sums[key] = sums.get(key, 0.0) + float(value.detach())
        if bar is not None:
            bar.set_postfix(loss=f"{float(total.detach()):.4g}", slam=int(slam))
    stepped = max(batches - skipped, 1)
    means = distributed.mean_over_ranks({f"loss_{k}": v / stepped for k, v in sums.items()}, ctx)
    return {"batches": batches, "skipped": skipped, **means}


def fit(
    task: TrainTask,
    training: TrainingParams,
    out_dir: str | Path,
    *,
    seed: int,
    use_slam: bool,
    resume: bool = False,
    curves_path: str | Path | None = None,
    meta: dict | None = None,
    desc: str = "train",
    mixed_precision: bool | None = None,
) -> FitResult:
    """Train `task.model` for `training.epochs` epochs into `out_dir`.

    use_slam: False for the baseline (never a SLAM epoch); True adds gamma * L_slam on the schedule's epochs.
    resume:   continue after the last epoch in `out_dir/checkpoint.pt` (same seed, use_slam, training params);
              on CPU the result is identical to an uninterrupted run. Without it an existing run is overwritten.
    curves_path: where the per-epoch CSV goes (default `out_dir/curves.csv`); rewritten after every epoch.
    meta:     stored with the final model (e.g. the params needed to rebuild it for evaluation).
    mixed_precision: bfloat16 autocast on CUDA; None takes the process default (`runtime.mixed_precision`).
    Under torchrun (see `diffslam.train.distributed`) every rank calls `fit` alike: the model is trained
    with DDP on each rank's share of every global batch; rank 0 alone writes checkpoints, curves and logs.
    The model must be built after `seed_everything(seed)` by the caller so its initial weights follow the seed.
    """
    out_dir = Path(out_dir)
    curves_path = Path(curves_path) if curves_path is not None else out_dir / "curves.csv"
    identity = _run_identity(training, seed, use_slam)
    ctx = distributed.setup(next(task.model.parameters()).device)
    amp = precision.enabled_by_default() if mixed_precision is None else mixed_precision
    optimiser, scheduler = build_optimiser(task.model.parameters(), training.optimiser)
    rows: list[dict] = []
    start = 1
    ckpt_path = out_dir / checkpoint.CHECKPOINT
    if resume and ckpt_path.is_file():
        state = checkpoint.load(ckpt_path, next(task.model.parameters()).device)
        checkpoint.check_resume_identity(state["identity"], identity, ckpt_path)
        task.model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        scheduler.load_state_dict(state["scheduler"])
        rows, start = state["curves"], state["epoch"] + 1
        if ctx.is_main:
            log.info("%s: resuming after epoch %d from %s", desc, state["epoch"], ckpt_path)
    losses = distributed.loss_function(task, ctx)
    if ctx.is_main:
        log.info("%s: %d epochs, SLAM epochs %s; %d process(es); writing %s and %s", desc, training.epochs,
                 slam_epochs(training, use_slam), ctx.world_size, out_dir, curves_path)
    with tqdm(range(start, training.epochs + 1), desc=desc, unit="epoch", initial=start - 1,
              total=training.epochs, disable=not ctx.is_main) as bar:
        for epoch in bar:
            slam = is_slam_epoch(epoch, training, use_slam)
            generator = seed_everything(derive_seed(seed, epoch))
            lr = optimiser.param_groups[0]["lr"]
            tic = time.perf_counter()
            stats = train_epoch(task, optimiser, training, slam, generator, bar, dist_ctx=ctx, losses=losses,
                                mixed_precision=amp)
            scheduler.step()
            rows.append({"epoch": epoch, "slam": int(slam), "lr": lr, "seconds": time.perf_counter() - tic, **stats})
            if stats["skipped"] == stats["batches"] and ctx.is_main:
                log.warning("%s: epoch %d had no finite loss", desc, epoch)
            if ctx.is_main:
                checkpoint.save({"identity": identity, "epoch": epoch, "model": task.model.state_dict(),
                                 "optimiser": optimiser.state_dict(), "scheduler": scheduler.state_dict(),
                                 "curves": rows}, ckpt_path)
                write_curves(rows, curves_path)
            distributed.barrier(ctx)
    if ctx.is_main:
        checkpoint.save({"state_dict": task.model.state_dict(), "meta": {**(meta or {}), **identity}},
                        out_dir / checkpoint.FINAL_MODEL)
        write_curves(rows, curves_path)
        log.info("%s: done; model in %s, curves in %s", desc, out_dir / checkpoint.FINAL_MODEL, curves_path)
    distributed.barrier(ctx)
    return FitResult(out_dir, curves_frame(rows))
