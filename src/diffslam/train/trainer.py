"""The training loop every model of the project shares: L = L_model + gamma * L_slam on a schedule.

A model plugs in through a `TrainTask` (see `diffslam.train`): its module, its batches for an epoch
(contiguous-scan windows on window epochs) and its loss terms for a batch. `fit` owns the rest: the
schedule (warm-up, then the SLAM loss every k-th epoch), the optimiser and StepLR, per-epoch seeding,
an atomic checkpoint after every epoch, `resume`, per-epoch curves CSV, a per-epoch wall-time CSV and a tqdm
bar, in named steps: `_prepare` (process group, optimiser), `_resume`, per epoch `_run_epoch` (train, validate) and
`_save_epoch` (checkpoint, curves, wall times), then `_final_weights` (the checkpoint rule) and `_save_final`.
The curves and the checkpoint hold results only (no wall time), so that two runs of the same inputs write
the same bytes; each epoch's seconds go to the timings file alone (`diffslam.train.curves`).

A fair comparison: the baseline is the SLAM run's matched control. Both variants train on the same
batches in the same order (windows of contiguous frames on the schedule's epochs), the baseline without
computing L_slam; at gamma = 0 the two end bit-identical on CPU. Both pick their final weights by one rule:
the best epoch of a per-epoch `Validation` when given, else the final epoch, which is then never a SLAM epoch.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import pandas as pd
import torch
from torch import nn
from tqdm import tqdm

from diffslam.config.training import TrainingParams
from diffslam.errors import ParamsError
from diffslam.train import checkpoint, distributed, precision, slam_gradient
from diffslam.train.curves import curves_frame, read_timings, write_curves, write_timings
from diffslam.train.schedule import build_optimiser, is_slam_epoch, is_window_epoch, slam_epochs
from diffslam.train.seeding import derive_seed, seed_everything

log = logging.getLogger(__name__)


class TrainTask(Protocol):
    """What `fit` needs from a model's task.

    model:   the module to optimise and checkpoint (already on its device).
    batches: the batches of one epoch, in order, drawn with `generator` (a seeded CPU torch.Generator);
             with windows=True (the schedule's epochs, in both variants) they must be windows of contiguous
             scans for the SLAM loss, and must not depend on whether the SLAM term is computed.
    losses:  scalar loss terms of one batch: "model" (L_model) always, "slam" (L_slam) when slam=True,
             any other keys are logged parts (e.g. "smoothl1"); only "model" and "slam" enter the total.
             slam=False on a window batch (the baseline's window epochs) must give the same "model" term
             as slam=True, without computing L_slam.
    """

    model: nn.Module

    def batches(self, windows: bool, generator: torch.Generator) -> Iterable[Any]: ...

    def losses(self, batch: Any, slam: bool) -> dict[str, torch.Tensor]: ...


@dataclass(frozen=True)
class Validation:
    """The per-epoch checkpoint rule: `metric(model) -> float` on the validation block after every epoch
    (recorded in the curves as `val_metric`); the best epoch's weights become the final model, ties going
    to the earlier epoch, a non-finite metric never best. The callable must leave the model's weights alone."""

    metric: Callable[[nn.Module], float]
    higher_is_better: bool = False

    def better(self, value: float, best: float | None) -> bool:
        """Whether `value` strictly beats `best` (None: nothing yet)."""
        if not math.isfinite(value):
            return False
        if best is None:
            return True
        return value > best if self.higher_is_better else value < best


@dataclass
class FitResult:
    """A finished run: its folder (checkpoint.pt, model.pt), per-epoch curves and the epoch of the final model."""

    out_dir: Path
    curves: pd.DataFrame
    selected_epoch: int = 0


def _run_identity(training: TrainingParams, seed: int, use_slam: bool) -> dict:
    return {"seed": seed, "use_slam": use_slam, "training": training.model_dump()}


def train_epoch(task: TrainTask, optimiser: torch.optim.Optimizer, training: TrainingParams, slam: bool,
                generator: torch.Generator, bar: tqdm | None = None, *,
                dist_ctx: distributed.DistContext | None = None, losses: Callable | None = None,
                mixed_precision: bool = False, windows: bool | None = None) -> dict:
    """One pass over the task's batches with optimiser steps; returns the epoch's mean loss terms
    (`loss_<term>`), counts (`batches`, `skipped`) and, for the "cap" and "balance" SLAM-gradient modes on
    a SLAM epoch, the mean `slam_grad_ratio` and `slam_grad_scale` (`diffslam.train.slam_gradient`).

    slam: whether L_slam is computed and added (gamma * L_slam); windows: whether the batches are windows
    of contiguous frames (None: as `slam`; the matched baseline passes slam=False, windows=True).
    `bar` (optional) shows the running loss.
    Under torch.distributed (`dist_ctx` active) this rank trains on its share of the batches
    (`distributed.RankBatchSampler`), `losses` is the DDP-wrapped loss (default `task.losses`), the skip
    of a non-finite batch is decided on all ranks together and the returned means are over all ranks.
    `mixed_precision`: bfloat16 autocast of the loss computation on CUDA (`diffslam.train.precision`)."""
    ctx = dist_ctx or distributed.DistContext()
    losses = losses or task.losses
    windows = slam if windows is None else windows
    gamma = _gamma(training) if slam else 0.0
    separate = slam and training.slam_gradient != "sum"
    loss_fn = task.losses if separate else losses  # separate gradients are averaged over ranks by hand
    device = next(task.model.parameters()).device
    params = [p for p in task.model.parameters() if p.requires_grad]
    task.model.train()
    sums: dict[str, float] = {}
    grad_sums: dict[str, float] = {}
    batches = skipped = 0
    rank_batches = distributed.RankBatchSampler(ctx)(task.batches(windows, generator))
    distributed.seed_rank(generator.initial_seed(), ctx)
    for batch in rank_batches:
        with precision.autocast(device, mixed_precision):
            terms = loss_fn(batch, slam)
        total = terms["model"] + (gamma * terms["slam"] if slam else 0.0)
        batches += 1
        if not distributed.all_finite(total, ctx):
            skipped += 1
            if not torch.isfinite(total):  # under DDP: the rank(s) where it is non-finite say so
                values = {k: float(v.detach()) for k, v in terms.items()}
                log.warning("non-finite loss in a batch (%s); batch skipped", values)
            if not separate:
                distributed.release_skipped(total, ctx)
            continue
        _optimiser_step(task, optimiser, training, terms, total, gamma, params if separate else None, ctx,
                        grad_sums)
        for key, value in {"total": total, **terms}.items():
            sums[key] = sums.get(key, 0.0) + float(value.detach())
        if bar is not None:
            bar.set_postfix(loss=f"{float(total.detach()):.4g}", slam=int(slam))
    stepped = max(batches - skipped, 1)
    means = {f"loss_{k}": v / stepped for k, v in sums.items()}
    means.update({k: v / stepped for k, v in grad_sums.items()})
    means = distributed.mean_over_ranks(means, ctx)
    return {"batches": batches, "skipped": skipped, **means}


def _optimiser_step(task: TrainTask, optimiser: torch.optim.Optimizer, training: TrainingParams,
                    terms: dict[str, torch.Tensor], total: torch.Tensor, gamma: float,
                    separate: list[nn.Parameter] | None, ctx: distributed.DistContext,
                    grad_sums: dict[str, float]) -> None:
    """One optimiser step on a batch's finite loss `total`: its gradient by backward, or, with `separate` (the
    trainable parameters, for the "cap" and "balance" SLAM-gradient modes), L_model's and L_slam's gradients
    joined by `diffslam.train.slam_gradient` (their statistics added to `grad_sums`); clipped when asked."""
    optimiser.zero_grad(set_to_none=True)
    if separate is not None:
        g_model, g_slam = slam_gradient.separate_gradients(terms["model"], terms["slam"], separate, ctx)
        scale, grad_stats = slam_gradient.slam_scale(g_model, g_slam, gamma, training.slam_gradient,
                                                     training.slam_grad_ratio)
        for p, g in zip(separate, slam_gradient.combine(g_model, g_slam, scale), strict=True):
            p.grad = g
        for key, value in grad_stats.items():
            grad_sums[key] = grad_sums.get(key, 0.0) + value
    else:
        total.backward()
    if training.optimiser.grad_clip is not None:
        nn.utils.clip_grad_norm_(task.model.parameters(), training.optimiser.grad_clip)
    optimiser.step()


def _gamma(training: TrainingParams) -> float:
    """The SLAM term's weight as a number; `gamma: auto` must have been resolved (`diffslam.train.gamma`)."""
    if isinstance(training.gamma, str):
        raise ParamsError("training.gamma is 'auto': resolve it from the gamma-selection stage's file with "
                          "diffslam.train.gamma.resolve_gamma(training, metrics/gamma/<model>.json) before fit")
    return float(training.gamma)


def fit(
    task: TrainTask,
    training: TrainingParams,
    out_dir: str | Path,
    *,
    seed: int,
    use_slam: bool,
    resume: bool = False,
    curves_path: str | Path | None = None,
    timings_path: str | Path | None = None,
    meta: dict | None = None,
    desc: str = "train",
    mixed_precision: bool | None = None,
    validation: Validation | None = None,
) -> FitResult:
    """Train `task.model` for `training.epochs` epochs into `out_dir`.

    use_slam: False for the baseline, the matched control: on the schedule's epochs it trains on the same
              windows as the SLAM run, without L_slam; True adds gamma * L_slam there.
    resume:   continue after the last epoch in `out_dir/checkpoint.pt` (same seed, use_slam, training params);
              on CPU the result is identical to an uninterrupted run. Without it an existing run is overwritten.
    curves_path: where the per-epoch CSV goes (default `out_dir/curves.csv`); rewritten after every epoch.
    timings_path: where each epoch's wall time goes (columns epoch, seconds), rewritten after every epoch; None
              writes none. Kept out of the curves and the checkpoint: the one output that differs between runs.
    meta:     stored with the final model (e.g. the params needed to rebuild it for evaluation).
    mixed_precision: bfloat16 autocast on CUDA; None takes the process default (`runtime.mixed_precision`).
    validation: the checkpoint rule (`Validation`): the final model is the best epoch's weights (also left
              in `task.model`). Without it the final model is the last epoch's, and a window epoch falling on
              the last epoch is dropped from the schedule (both variants), so no run ends on a SLAM epoch.
    `training.gamma` must be a number for the SLAM run (resolve `auto` with `diffslam.train.gamma.resolve_gamma`);
    the baseline never uses it, so it runs with `auto` unresolved (its stage needs no gamma file).
    Under torchrun (see `diffslam.train.distributed`) every rank calls `fit` alike: the model is trained
    with DDP on each rank's share of every global batch; rank 0 alone writes checkpoints, curves and logs.
    The model must be built after `seed_everything(seed)` by the caller so its initial weights follow the seed.
    """
    if use_slam:
        _gamma(training)
    run = _prepare(task, training, out_dir, seed, use_slam, curves_path, timings_path, mixed_precision)
    if resume:
        _resume(task, run, desc)
    losses = distributed.loss_function(task, run.ctx)
    last_model_only = validation is None
    if run.ctx.is_main:
        log.info("%s: %d epochs, window epochs %s, SLAM epochs %s; checkpoint rule: %s; %d process(es); "
                 "writing %s and %s", desc, training.epochs,
                 slam_epochs(training, True, last_model_only=last_model_only),
                 slam_epochs(training, use_slam, last_model_only=last_model_only),
                 "final epoch" if validation is None else "best validation epoch", run.ctx.world_size, run.out_dir,
                 run.curves_path)
    with tqdm(range(run.start, training.epochs + 1), desc=desc, unit="epoch", initial=run.start - 1,
              total=training.epochs, disable=not run.ctx.is_main) as bar:
        for epoch in bar:
            _run_epoch(task, training, run, epoch, use_slam, validation, losses, bar, desc)
            _save_epoch(task, run, epoch)
    selected = _final_weights(task, run, validation, desc)
    _save_final(task, run, selected, validation, meta, desc)
    return FitResult(run.out_dir, curves_frame(run.rows), selected)


@dataclass
class _Run:
    """A `fit` in progress: where it writes, its identity (what a resume must match), its process context,
    optimiser and StepLR, and what it has so far (the curves' rows, the wall times, the validation rule's best
    {"epoch", "metric", "model"}, the first epoch still to train)."""

    out_dir: Path
    curves_path: Path
    timings_path: str | Path | None
    identity: dict
    seed: int
    ctx: distributed.DistContext
    amp: bool
    optimiser: torch.optim.Optimizer
    scheduler: torch.optim.lr_scheduler.LRScheduler
    rows: list[dict] = field(default_factory=list)
    timings: list[dict] = field(default_factory=list)
    best: dict | None = None
    start: int = 1

    @property
    def checkpoint_path(self) -> Path:
        return self.out_dir / checkpoint.CHECKPOINT


def _prepare(task: TrainTask, training: TrainingParams, out_dir: str | Path, seed: int, use_slam: bool,
             curves_path: str | Path | None, timings_path: str | Path | None, mixed_precision: bool | None) -> _Run:
    """A fresh run's state: the process group joined, mixed precision decided, the optimiser built."""
    out_dir = Path(out_dir)
    curves_path = Path(curves_path) if curves_path is not None else out_dir / "curves.csv"
    identity = _run_identity(training, seed, use_slam)
    ctx = distributed.setup(next(task.model.parameters()).device)
    amp = precision.enabled_by_default() if mixed_precision is None else mixed_precision
    optimiser, scheduler = build_optimiser(task.model.parameters(), training.optimiser)
    return _Run(out_dir, curves_path, timings_path, identity, seed, ctx, amp, optimiser, scheduler)


def _resume(task: TrainTask, run: _Run, desc: str) -> None:
    """Continue `run` after the last epoch of its checkpoint, when there is one (its identity must match): the
    weights, optimiser, StepLR, curves, wall times and the validation rule's best so far."""
    path = run.checkpoint_path
    if not path.is_file():
        return
    state = checkpoint.load(path, next(task.model.parameters()).device)
    checkpoint.check_resume_identity(state["identity"], run.identity, path)
    checkpoint.load_weights(task.model, state["model"], path)
    run.optimiser.load_state_dict(state["optimiser"])
    run.scheduler.load_state_dict(state["scheduler"])
    run.rows, run.start = state["curves"], state["epoch"] + 1
    run.timings = read_timings(run.timings_path, before=run.start) if run.timings_path is not None else []
    run.best = state.get("best")
    if run.ctx.is_main:
        log.info("%s: resuming after epoch %d from %s", desc, state["epoch"], path)


def _run_epoch(task: TrainTask, training: TrainingParams, run: _Run, epoch: int, use_slam: bool,
               validation: Validation | None, losses: Callable, bar: tqdm, desc: str) -> None:
    """Train epoch `epoch` (its windows and SLAM term by the schedule, its batches drawn from the epoch's seed),
    step StepLR, validate when there is a rule, and append the epoch's row and wall time to `run`."""
    last_model_only = validation is None
    windows = is_window_epoch(epoch, training, last_model_only=last_model_only)
    slam = is_slam_epoch(epoch, training, use_slam, last_model_only=last_model_only)
    generator = seed_everything(derive_seed(run.seed, epoch))
    lr = run.optimiser.param_groups[0]["lr"]
    tic = time.perf_counter()
    stats = train_epoch(task, run.optimiser, training, slam, generator, bar, dist_ctx=run.ctx, losses=losses,
                        mixed_precision=run.amp, windows=windows)
    run.scheduler.step()
    run.timings.append({"epoch": epoch, "seconds": time.perf_counter() - tic})
    row = {"epoch": epoch, "slam": int(slam), "windows": int(windows), "lr": lr, **stats}
    if validation is not None:
        run.best = _validate(task, validation, epoch, run.best, row)
    run.rows.append(row)
    if stats["skipped"] == stats["batches"] and run.ctx.is_main:
        log.warning("%s: epoch %d had no finite loss", desc, epoch)


def _save_epoch(task: TrainTask, run: _Run, epoch: int) -> None:
    """Rank 0: the checkpoint after epoch `epoch` (atomic), the curves and the wall times so far; then every
    rank waits for it."""
    if run.ctx.is_main:
        checkpoint.save({"identity": run.identity, "epoch": epoch, "model": task.model.state_dict(),
                         "optimiser": run.optimiser.state_dict(), "scheduler": run.scheduler.state_dict(),
                         "curves": run.rows, "best": run.best}, run.checkpoint_path)
        write_curves(run.rows, run.curves_path)
        if run.timings_path is not None:
            write_timings(run.timings, run.timings_path)
    distributed.barrier(run.ctx)


def _final_weights(task: TrainTask, run: _Run, validation: Validation | None, desc: str) -> int:
    """The checkpoint rule: the epoch of the final model; with a validation rule its best epoch's weights are
    loaded into `task.model` (`ParamsError` when no epoch had a finite metric), without it the last epoch's."""
    if validation is None:
        return run.rows[-1]["epoch"] if run.rows else 0
    if run.best is None:
        raise ParamsError(f"{desc}: no epoch had a finite validation metric; no checkpoint to select")
    task.model.load_state_dict(run.best["model"])
    return run.best["epoch"]


def _save_final(task: TrainTask, run: _Run, selected: int, validation: Validation | None, meta: dict | None,
                desc: str) -> None:
    """Rank 0: the final model with its meta (the caller's, the run's identity, the selected epoch and the rule)
    and the curves once more; then every rank waits for it."""
    if run.ctx.is_main:
        rule = "final epoch" if validation is None else "best validation epoch"
        final_meta = {**(meta or {}), **run.identity, "selected_epoch": selected, "checkpoint_rule": rule}
        checkpoint.save({"state_dict": task.model.state_dict(), "meta": final_meta},
                        run.out_dir / checkpoint.FINAL_MODEL)
        write_curves(run.rows, run.curves_path)
        log.info("%s: done; model (epoch %d, %s) in %s, curves in %s", desc, selected, rule,
                 run.out_dir / checkpoint.FINAL_MODEL, run.curves_path)
    distributed.barrier(run.ctx)


def _validate(task: TrainTask, validation: Validation, epoch: int, best: dict | None, row: dict) -> dict | None:
    """Record the epoch's validation metric in `row`; the new best (a copy of the weights) or the old one."""
    value = float(validation.metric(task.model))
    row["val_metric"] = value
    if not validation.better(value, None if best is None else best["metric"]):
        return best
    weights = {k: v.detach().clone() for k, v in task.model.state_dict().items()}
    return {"epoch": epoch, "metric": value, "model": weights}
