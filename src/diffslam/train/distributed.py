"""Data-parallel training with torch.distributed: process group, batch sampler, DDP, reductions.

Under `torchrun` (`python -m torch.distributed.run`) every process sees RANK, WORLD_SIZE and LOCAL_RANK
in its environment; without them the run is a single process and every helper here is the identity, so
single-process training is unchanged bit for bit.

Data parallelism in this project:
- Every rank draws the same epoch batches (same seeded generator), and `RankBatchSampler` deals whole
  task batches to the ranks: step s of rank r trains on batch s * world + r. A task's batch is never cut,
  so a SLAM batch stays windows of contiguous scans on every rank. The global batch of one optimiser step
  is `world` task batches: a run with per-rank `batch_size` b on W ranks takes the same steps as one
  process with batch size W * b (for losses that are means over the batch's items).
- The task's loss computation is wrapped in a module (`TaskLoss`) inside `DistributedDataParallel`, so
  gradients are averaged over ranks whatever path the task's forward takes through its model.
- Logged losses are averaged over ranks (`mean_over_ranks`); the skip of a non-finite batch is decided
  jointly (`all_finite`) so that all ranks take the same steps.
- Only rank 0 writes checkpoints, curves and logs (`DistContext.is_main`), between barriers.
Back-ends: gloo for CPU tensors, nccl for CUDA (each process on cuda:LOCAL_RANK).
"""

from __future__ import annotations

import atexit
import logging
import math
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import torch
import torch.distributed as dist
from torch import nn
from torch.nn.parallel import DistributedDataParallel

from diffslam.train.environment import under_torchrun
from diffslam.train.seeding import derive_seed, seed_everything

log = logging.getLogger(__name__)



@dataclass(frozen=True)
class DistContext:
    """This process's place in the run: global rank, number of processes, rank on this machine."""

    rank: int = 0
    world_size: int = 1
    local_rank: int = 0

    @property
    def active(self) -> bool:
        """Whether there is more than one process (gradients and logs are reduced over them)."""
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        """Rank 0: the one process that writes checkpoints, curves and progress."""
        return self.rank == 0


def env_context() -> DistContext:
    """The `DistContext` from torchrun's environment variables (a single process without them)."""
    if not under_torchrun():
        return DistContext()
    return DistContext(int(os.environ["RANK"]), int(os.environ["WORLD_SIZE"]), int(os.environ["LOCAL_RANK"]))


def local_device(device: torch.device) -> torch.device:
    """`device` with the CUDA index of this process: cuda -> cuda:LOCAL_RANK under torchrun (else unchanged)."""
    if device.type == "cuda" and device.index is None and under_torchrun():
        return torch.device("cuda", env_context().local_rank)
    return device


def setup(device: torch.device) -> DistContext:
    """Join the process group of a torchrun launch (once per process; nccl for CUDA, gloo for CPU).

    A single process (no torchrun environment, or WORLD_SIZE 1) joins nothing. The group is left at exit.
    """
    ctx = env_context()
    if not ctx.active or dist.is_initialized():
        return ctx
    backend = "nccl" if device.type == "cuda" else "gloo"
    if device.type == "cuda":
        torch.cuda.set_device(local_device(device))
    dist.init_process_group(backend=backend)
    atexit.register(teardown)
    log.info("rank %d of %d joined the %s process group", ctx.rank, ctx.world_size, backend)
    return ctx


def teardown() -> None:
    """Leave the process group, if this process joined one."""
    if dist.is_initialized():
        dist.destroy_process_group()


def barrier(ctx: DistContext) -> None:
    """Wait for every rank (no-op in a single process)."""
    if ctx.active:
        dist.barrier()


class RankBatchSampler:
    """Deals an epoch's task batches to the ranks, whole: rank r gets batches r, r + W, r + 2W, ...

    Every rank must pass the same list (the same seeded generator makes it so). When the number of
    batches is not a multiple of W it is padded by cycling from the epoch's first batches (as
    `torch.utils.data.DistributedSampler` pads), so that every rank takes the same number of steps.
    """

    def __init__(self, ctx: DistContext):
        self.ctx = ctx

    def __call__(self, batches: Iterable[Any]) -> list[Any] | Iterable[Any]:
        if not self.ctx.active:
            return batches
        batches = list(batches)
        if not batches:
            return []
        world = self.ctx.world_size
        total = math.ceil(len(batches) / world) * world
        padded = [batches[i % len(batches)] for i in range(total)]
        return padded[self.ctx.rank::world]


class TaskLoss(nn.Module):
    """A task's loss computation as a module, so DDP can wrap it: forward(batch, slam) -> task.losses(...).

    The task's model is registered as the submodule `model` (its parameters are what DDP synchronises);
    the task may reach them through any path (its own forward callable, frozen parts around them).
    """

    def __init__(self, task: Any):
        super().__init__()
        self.model = task.model
        self.task = task

    def forward(self, batch: Any, slam: bool) -> dict[str, torch.Tensor]:
        return self.task.losses(batch, slam)


def loss_function(task: Any, ctx: DistContext) -> Callable[[Any, bool], dict[str, torch.Tensor]]:
    """`task.losses` itself in a single process; a DDP-wrapped `TaskLoss` under torch.distributed.

    DDP broadcasts rank 0's parameters and buffers at construction, so all ranks start alike. Inputs are
    not moved (`device_ids=None`): the task puts its batches on its device as in one process. Every
    trainable parameter of the model must take part in every batch's loss (DDP's default; it raises,
    naming the parameters, otherwise).
    """
    if not ctx.active:
        return task.losses
    return DistributedDataParallel(TaskLoss(task), device_ids=None)


def _reduce_device() -> torch.device:
    """Where reduction tensors live: the current CUDA device for nccl, CPU for gloo."""
    if dist.get_backend() == "nccl":
        return torch.device("cuda", torch.cuda.current_device())
    return torch.device("cpu")


def all_finite(total: torch.Tensor, ctx: DistContext) -> bool:
    """Whether the batch loss is finite on every rank (a non-finite loss anywhere skips the step everywhere)."""
    finite = bool(torch.isfinite(total))
    if not ctx.active:
        return finite
    flag = torch.tensor([0.0 if finite else 1.0], device=_reduce_device())
    dist.all_reduce(flag, op=dist.ReduceOp.MAX)
    return bool(flag.item() == 0.0)


def release_skipped(total: torch.Tensor, ctx: DistContext) -> None:
    """After a jointly skipped batch: run its backward anyway under DDP (gradients are discarded, no step
    is taken) so that every rank's gradient reducer completes the iteration; nothing in a single process."""
    if ctx.active and total.requires_grad:
        total.backward()


def mean_over_ranks(values: dict[str, float], ctx: DistContext) -> dict[str, float]:
    """Average per-rank scalars (e.g. an epoch's mean loss terms) over all ranks; identity in one process.

    Keys missing on some rank count as 0 there (all ranks see the same keys in practice)."""
    if not ctx.active:
        return values
    key_lists: list[list[str]] = [[] for _ in range(ctx.world_size)]
    dist.all_gather_object(key_lists, sorted(values))
    keys = sorted(set().union(*key_lists))
    if not keys:
        return {}
    data = torch.tensor([values.get(k, 0.0) for k in keys], dtype=torch.float64, device=_reduce_device())
    dist.all_reduce(data, op=dist.ReduceOp.SUM)
    return dict(zip(keys, (data / ctx.world_size).tolist(), strict=True))


def seed_rank(epoch_seed: int, ctx: DistContext) -> None:
    """Give ranks > 0 their own global random streams (dropout, augmentation) for the epoch.

    Rank 0 keeps the epoch seed, so a single process is untouched; rank r > 0 is seeded from
    (epoch seed, r), so a resumed run draws the same numbers as an uninterrupted one on every rank.
    """
    if ctx.active and ctx.rank > 0:
        seed_everything(derive_seed(epoch_seed, ctx.rank))
