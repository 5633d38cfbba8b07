"""One training run of a small deterministic task, as a script: run under torchrun by the distributed tests.

    python -m torch.distributed.run --standalone --nproc_per_node 2 tests/distributed_worker.py OUT --batch-size 8

Every rank builds the same task and calls `fit`, as `diffslam train ...` does under torchrun.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from torch import nn

from diffslam.atomic import write_json
from diffslam.config.training import OptimiserParams, TrainingParams
from diffslam.train import fit, seed_everything
from diffslam.train.distributed import env_context

ITEMS = 64
POISON = 5  # a batch holding this item has a NaN loss (skipped by every rank together)


class PlaneTask:
    """Fit y = A x + b (x in R^3) with an MLP; the loss is a mean over the batch's items, so a global batch
    split into equal halves has the mean of the halves' gradients. 'slam' pulls the last bias to 0.
    A batch that holds item POISON has a NaN loss."""

    def __init__(self, batch_size: int, crash_at_epoch: int | None = None):
        self.model = nn.Sequential(nn.Linear(3, 16), nn.Tanh(), nn.Linear(16, 1))
        gen = torch.Generator().manual_seed(7)
        self.x = torch.randn(ITEMS, 3, generator=gen)
        self.y = self.x @ torch.tensor([[1.5], [-2.0], [0.5]]) + 0.3
        self.batch_size, self.crash_at_epoch, self.calls = batch_size, crash_at_epoch, 0

    def batches(self, slam: bool, generator: torch.Generator) -> list[torch.Tensor]:
        self.calls += 1
        if self.calls == self.crash_at_epoch:
            raise KeyboardInterrupt("simulated kill")
        order = torch.randperm(ITEMS, generator=generator)
        return list(order.split(self.batch_size))

    def losses(self, batch: torch.Tensor, slam: bool) -> dict[str, torch.Tensor]:
        pred = self.model(self.x[batch])
        model = ((pred - self.y[batch]) ** 2).mean()
        if bool((batch == POISON).any()):
            model = model * float("nan")
        terms = {"model": model, "mae": (pred - self.y[batch]).abs().mean().detach()}
        if slam:
            terms["slam"] = self.model[2].bias.pow(2).sum()
        return terms


def training(epochs: int = 5) -> TrainingParams:
    """Warm-up 1 epoch, SLAM every 2nd epoch after it; SGD with momentum and weight decay, step decay."""
    return TrainingParams(epochs=epochs, warmup_epochs=1, slam_every=2, gamma=0.5, batch_size=8,
                          optimiser=OptimiserParams(lr=0.05, lr_step_epochs=2, lr_decay=0.5, grad_clip=5.0))


def run(out: str | Path, batch_size: int, crash_at_epoch: int | None = None, resume: bool = False,
        seed: int = 3, init_seed: int | None = None):
    """Seed, build the task and fit it into `out` (what every rank does); `init_seed` seeds the initial
    weights differently (a fresh process that resumes: its weights are all replaced by the checkpoint)."""
    seed_everything(seed if init_seed is None else init_seed)
    task = PlaneTask(batch_size, crash_at_epoch)
    return fit(task, training(), out, seed=seed, use_slam=True, resume=resume, meta={"task": "plane"})


def main() -> None:
    """OUT/straight: an uninterrupted run; OUT/resumed: killed at the start of epoch 3, then resumed.
    OUT/killed.json (rank 0): what the killed run left (model.pt present?, rows of curves.csv)."""
    parser = argparse.ArgumentParser()
    parser.add_argument("out", type=Path)
    parser.add_argument("--batch-size", type=int, required=True)
    args = parser.parse_args()
    torch.set_num_threads(1)
    run(args.out / "straight", args.batch_size)
    try:
        run(args.out / "resumed", args.batch_size, crash_at_epoch=3)
    except KeyboardInterrupt:
        pass
    if env_context().is_main:
        rows = len((args.out / "resumed" / "curves.csv").read_text().splitlines()) - 1
        write_json(args.out / "killed.json", {"model_pt": (args.out / "resumed" / "model.pt").exists(),
                                              "curves_rows": rows})
    run(args.out / "resumed", args.batch_size, resume=True, init_seed=123)


if __name__ == "__main__":
    main()
