"""The shared trainer: schedule, curves, checkpoints, resume identical to an uninterrupted run."""

from __future__ import annotations

import pandas as pd
import pytest
import torch
from torch import nn

from diffslam.config.training import OptimiserParams, TrainingParams
from diffslam.errors import ParamsError
from diffslam.train import fit, is_slam_epoch, load_model_state, seed_everything, slam_epochs


class LineTask:
    """Fit y = 3x - 1 with a dropout layer (so per-epoch seeding matters); 'slam' pulls the bias to 0."""

    def __init__(self, crash_at_epoch: int | None = None):
        self.model = nn.Sequential(nn.Linear(1, 8), nn.Dropout(0.2), nn.Linear(8, 1))
        self.x = torch.linspace(-1, 1, 32)[:, None]
        self.y = 3 * self.x - 1
        self.calls = 0
        self.crash_at_epoch = crash_at_epoch
        self.slam_calls = 0

    def batches(self, slam, generator):
        self.calls += 1
        if self.calls == self.crash_at_epoch:
            raise KeyboardInterrupt("simulated kill")
        order = torch.randperm(32, generator=generator)
        size = 16 if slam else 8
        return [order[i:i + size] for i in range(0, 32, size)]

    def losses(self, batch, slam):
        pred = self.model(self.x[batch])
        terms = {"model": ((pred - self.y[batch]) ** 2).mean()}
        if slam:
            self.slam_calls += 1
            terms["slam"] = self.model[2].bias.pow(2).sum()
        return terms


def _training(epochs=6) -> TrainingParams:
    return TrainingParams(epochs=epochs, warmup_epochs=2, slam_every=2, gamma=0.5, batch_size=8,
                          optimiser=OptimiserParams(lr=0.05, lr_step_epochs=2, lr_decay=0.5))


def test_paper_schedule_has_27_slam_epochs():
    paper = TrainingParams(epochs=150, warmup_epochs=15, slam_every=5)
    epochs = slam_epochs(paper, use_slam=True)
    assert len(epochs) == 27 and epochs[0] == 20 and epochs[-1] == 150
    assert slam_epochs(paper, use_slam=False) == []
    assert not is_slam_epoch(15, paper, True) and is_slam_epoch(25, paper, True)


def test_fit_writes_curves_and_model(tmp_path):
    seed_everything(0)
    task = LineTask()
    result = fit(task, _training(), tmp_path / "run", seed=0, use_slam=True, meta={"name": "line"})
    curves = pd.read_csv(tmp_path / "run" / "curves.csv")
    assert list(curves["epoch"]) == [1, 2, 3, 4, 5, 6]
    assert list(curves["slam"]) == [0, 0, 0, 1, 0, 1]
    assert curves["loss_slam"].isna().tolist() == [True, True, True, False, True, False]
    assert list(curves["batches"]) == [4, 4, 4, 2, 4, 2]
    assert list(curves["lr"]) == pytest.approx([0.05, 0.05, 0.025, 0.025, 0.0125, 0.0125])
    assert (curves["seconds"] > 0).all()
    assert curves["loss_model"].iloc[-1] < curves["loss_model"].iloc[0]
    slam_rows = curves[curves["slam"] == 1]
    assert (slam_rows["loss_total"] - slam_rows["loss_model"] - 0.5 * slam_rows["loss_slam"]).abs().max() < 1e-5
    state, meta = load_model_state(tmp_path / "run")
    assert meta["name"] == "line" and meta["seed"] == 0 and meta["use_slam"] is True
    assert torch.equal(state["2.bias"], task.model[2].bias.detach())
    assert len(result.curves) == 6


def test_resume_after_a_kill_is_identical_to_an_uninterrupted_run(tmp_path):
    seed_everything(1)
    straight = LineTask()
    fit(straight, _training(), tmp_path / "a", seed=1, use_slam=True)

    seed_everything(1)
    killed = LineTask(crash_at_epoch=4)
    with pytest.raises(KeyboardInterrupt):
        fit(killed, _training(), tmp_path / "b", seed=1, use_slam=True)
    assert not (tmp_path / "b" / "model.pt").exists()
    assert len(pd.read_csv(tmp_path / "b" / "curves.csv")) == 3

    seed_everything(123)  # a fresh process: different initial weights, all replaced by the checkpoint
    resumed = LineTask()
    fit(resumed, _training(), tmp_path / "b", seed=1, use_slam=True, resume=True)
    for a, b in zip(straight.model.parameters(), resumed.model.parameters(), strict=True):
        assert torch.equal(a, b)
    cols = ["epoch", "slam", "lr", "loss_total", "loss_model", "loss_slam"]
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "a" / "curves.csv")[cols],
                                  pd.read_csv(tmp_path / "b" / "curves.csv")[cols])


def test_resume_refuses_another_runs_checkpoint(tmp_path):
    seed_everything(0)
    fit(LineTask(), _training(3), tmp_path / "run", seed=0, use_slam=False)
    with pytest.raises(ParamsError, match="seed 0"):
        fit(LineTask(), _training(3), tmp_path / "run", seed=5, use_slam=False, resume=True)


def test_baseline_never_computes_the_slam_term(tmp_path):
    seed_everything(0)
    task = LineTask()
    fit(task, _training(), tmp_path / "run", seed=0, use_slam=False)
    assert task.slam_calls == 0


def test_non_finite_batches_are_skipped(tmp_path):
    class NanTask(LineTask):
        def losses(self, batch, slam):
            terms = super().losses(batch, slam)
            return {"model": terms["model"] * float("nan")} if batch[0] % 2 == 0 else terms

    seed_everything(0)
    task = NanTask()
    fit(task, _training(2), tmp_path / "run", seed=0, use_slam=False)
    curves = pd.read_csv(tmp_path / "run" / "curves.csv")
    assert (curves["skipped"] > 0).all() and (curves["skipped"] < curves["batches"]).all()
    assert all(torch.isfinite(p).all() for p in task.model.parameters())
