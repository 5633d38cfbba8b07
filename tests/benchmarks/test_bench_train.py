"""benchmarks/bench_train.py's epoch timing: wall and CPU seconds of each baseline and SLAM epoch, and the SLAM
epochs are the ones that compute the SLAM term."""

from __future__ import annotations

import torch
from helpers.scripts import load_script
from torch import nn

from diffslam.config.training import OptimiserParams, TrainingParams


def _bench():
    return load_script("benchmarks/bench_train.py")


class _Task:
    """A linear model on fixed data; the SLAM term is a second, costlier loss, counted when computed."""

    def __init__(self):
        self.model = nn.Linear(8, 1)
        self.x = torch.randn(64, 8, generator=torch.Generator().manual_seed(0))
        self.slam_calls = 0

    def batches(self, windows, generator):
        return [list(range(k, k + 16)) for k in range(0, 64, 16)]

    def losses(self, batch, slam):
        out = self.model(self.x[batch])
        terms = {"model": out.pow(2).mean()}
        if slam:
            self.slam_calls += 1
            terms["slam"] = sum((out - i).abs().mean() for i in range(50))
        return terms


def test_time_epochs_gives_wall_and_cpu_seconds_of_every_epoch():
    task = _Task()
    training = TrainingParams(epochs=2, warmup_epochs=0, gamma=1.0, batch_size=16, slam_gradient="sum",
                              optimiser=OptimiserParams(name="adam", lr=1e-3))
    times = _bench().time_epochs(task, training, 2)
    assert set(times) == {"baseline", "slam", "baseline_cpu", "slam_cpu"}
    assert all(len(v) == 2 and all(t > 0 for t in v) for v in times.values())
    assert task.slam_calls == 2 * 4  # only the SLAM epochs' batches computed the SLAM term
