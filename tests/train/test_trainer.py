"""The shared trainer: schedule, curves, checkpoints, resume identical to an uninterrupted run."""

from __future__ import annotations

import pandas as pd
import pytest
import torch
from torch import nn

from diffslam.config.training import OptimiserParams, TrainingParams
from diffslam.errors import ParamsError
from diffslam.train import Validation, fit, is_slam_epoch, load_model_state, seed_everything, slam_epochs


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
    result = fit(task, _training(), tmp_path / "run", seed=0, use_slam=True, meta={"name": "line"},
                 timings_path=tmp_path / "timings.csv")
    curves = pd.read_csv(tmp_path / "run" / "curves.csv")
    assert list(curves["epoch"]) == [1, 2, 3, 4, 5, 6]
    # without a validator the window epoch 6 (the last) is dropped: both variants end on a model-only epoch
    assert list(curves["slam"]) == [0, 0, 0, 1, 0, 0] and list(curves["windows"]) == [0, 0, 0, 1, 0, 0]
    assert curves["loss_slam"].isna().tolist() == [True, True, True, False, True, True]
    assert list(curves["batches"]) == [4, 4, 4, 2, 4, 4]
    assert list(curves["lr"]) == pytest.approx([0.05, 0.05, 0.025, 0.025, 0.0125, 0.0125])
    assert "seconds" not in curves  # wall time is no result: it goes to the timings file alone
    timings = pd.read_csv(tmp_path / "timings.csv")
    assert list(timings.columns) == ["epoch", "seconds"] and list(timings["epoch"]) == [1, 2, 3, 4, 5, 6]
    assert (timings["seconds"] > 0).all()
    assert curves["loss_model"].iloc[-1] < curves["loss_model"].iloc[0]
    slam_rows = curves[curves["slam"] == 1]
    assert (slam_rows["loss_total"] - slam_rows["loss_model"] - 0.5 * slam_rows["loss_slam"]).abs().max() < 1e-5
    state, meta = load_model_state(tmp_path / "run")
    assert meta["name"] == "line" and meta["seed"] == 0 and meta["use_slam"] is True
    assert meta["selected_epoch"] == 6 and meta["checkpoint_rule"] == "final epoch"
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


def test_two_runs_write_the_same_bytes_but_for_the_timings(tmp_path):
    """The run folder (checkpoint, final model) and the curves depend on the inputs alone, so that their DVC
    hashes and the committed curves reproduce; only the timings file holds wall time."""
    for name in ("a", "b"):
        seed_everything(3)
        fit(LineTask(), _training(4), tmp_path / name, seed=3, use_slam=True, timings_path=tmp_path / f"{name}.csv")
    for file in ("checkpoint.pt", "model.pt", "curves.csv"):
        assert (tmp_path / "a" / file).read_bytes() == (tmp_path / "b" / file).read_bytes(), file
    assert b"seconds" not in (tmp_path / "a" / "checkpoint.pt").read_bytes()
    assert len(pd.read_csv(tmp_path / "a.csv")) == 4


def test_resume_keeps_the_timings_of_the_epochs_before_the_kill(tmp_path):
    seed_everything(1)
    with pytest.raises(KeyboardInterrupt):
        fit(LineTask(crash_at_epoch=4), _training(), tmp_path / "run", seed=1, use_slam=True,
            timings_path=tmp_path / "t.csv")
    before = pd.read_csv(tmp_path / "t.csv")
    assert list(before["epoch"]) == [1, 2, 3]
    fit(LineTask(), _training(), tmp_path / "run", seed=1, use_slam=True, resume=True, timings_path=tmp_path / "t.csv")
    after = pd.read_csv(tmp_path / "t.csv")
    assert list(after["epoch"]) == [1, 2, 3, 4, 5, 6]
    assert after["seconds"].iloc[:3].tolist() == pytest.approx(before["seconds"].tolist())


def test_a_timings_file_of_another_kind_is_named(tmp_path):
    from diffslam.errors import DataError
    from diffslam.train.curves import read_timings

    bad = tmp_path / "t.csv"
    bad.write_text("epoch,loss\n1,0.5\n")
    with pytest.raises(DataError, match="t.csv: not a timings CSV"):
        read_timings(bad, before=3)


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


def _params(a: nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in a.parameters()]


@pytest.mark.parametrize("mode", ["sum", "cap", "balance"])
def test_matched_control_is_bit_identical_to_the_slam_run_at_gamma_zero(tmp_path, mode):
    """The baseline trains on the SLAM run's windows in the same order: at gamma = 0 (the SLAM term computed,
    its gradient non-zero, its weight 0) the two runs end with bit-identical weights; at gamma > 0 they differ."""
    def run(use_slam: bool, gamma: float, name: str) -> tuple[LineTask, pd.DataFrame]:
        training = _training().model_copy(update={"gamma": gamma, "slam_gradient": mode})
        seed_everything(3)
        task = LineTask()
        fit(task, training, tmp_path / name, seed=3, use_slam=use_slam)
        return task, pd.read_csv(tmp_path / name / "curves.csv")

    slam, slam_curves = run(True, 0.0, "slam")
    base, base_curves = run(False, 0.0, "base")
    assert slam.slam_calls > 0 and base.slam_calls == 0
    assert list(base_curves["windows"]) == list(slam_curves["windows"]) == [0, 0, 0, 1, 0, 0]
    assert list(base_curves["batches"]) == list(slam_curves["batches"]) == [4, 4, 4, 2, 4, 4]
    for a, b in zip(slam.model.parameters(), base.model.parameters(), strict=True):
        assert torch.equal(a, b)
    weighted, _ = run(True, 0.5, "weighted")
    assert not torch.equal(weighted.model[2].bias, base.model[2].bias)


def test_slam_term_has_a_gradient_in_the_toy(tmp_path):
    """The bit-identity above is not vacuous: the toy's SLAM term moves the bias."""
    task = LineTask()
    task.model[2].bias.data.fill_(1.0)
    batch = task.batches(True, torch.Generator().manual_seed(0))[0]
    (grad,) = torch.autograd.grad(task.losses(batch, True)["slam"], [task.model[2].bias])
    assert float(grad.abs().sum()) > 0


def test_cap_mode_limits_the_slam_gradient_and_logs_the_ratio(tmp_path):
    seed_everything(0)
    training = _training().model_copy(update={"gamma": 1000.0, "slam_gradient": "cap", "slam_grad_ratio": 0.5})
    fit(LineTask(), training, tmp_path / "run", seed=0, use_slam=True)
    curves = pd.read_csv(tmp_path / "run" / "curves.csv")
    row = curves[curves["slam"] == 1].iloc[0]
    assert row["slam_grad_ratio"] > 0 and 0 < row["slam_grad_scale"] < 1
    assert curves.loc[curves["slam"] == 0, "slam_grad_ratio"].isna().all()


def test_validation_rule_keeps_the_best_epoch(tmp_path):
    """The final model is the best validation epoch's weights, ties to the earlier epoch; a SLAM epoch may
    then be the last epoch (it is not dropped)."""
    snapshots: list[list[torch.Tensor]] = []
    scores = [5.0, 2.0, 3.0, 2.0, float("nan"), 4.0]

    def metric(model: nn.Module) -> float:
        snapshots.append(_params(model))
        return scores[len(snapshots) - 1]

    seed_everything(0)
    task = LineTask()
    result = fit(task, _training(), tmp_path / "run", seed=0, use_slam=True, validation=Validation(metric))
    curves = pd.read_csv(tmp_path / "run" / "curves.csv")
    assert list(curves["slam"]) == [0, 0, 0, 1, 0, 1]
    assert curves["val_metric"].tolist()[:4] == scores[:4]
    assert result.selected_epoch == 2
    state, meta = load_model_state(tmp_path / "run")
    assert meta["selected_epoch"] == 2 and meta["checkpoint_rule"] == "best validation epoch"
    for saved, kept, live in zip(state.values(), snapshots[1], task.model.parameters(), strict=True):
        assert torch.equal(saved, kept) and torch.equal(live, kept)


def test_validation_rule_with_higher_is_better_and_resume(tmp_path):
    def metric(model: nn.Module) -> float:
        return float(-(model[2].bias.detach() + 1.0).abs().sum())  # bias near -1 (the line's offset) is better

    rule = Validation(metric, higher_is_better=True)
    seed_everything(1)
    straight = LineTask()
    first = fit(straight, _training(), tmp_path / "a", seed=1, use_slam=True, validation=rule)
    seed_everything(1)
    with pytest.raises(KeyboardInterrupt):
        fit(LineTask(crash_at_epoch=4), _training(), tmp_path / "b", seed=1, use_slam=True, validation=rule)
    seed_everything(7)
    second = fit(LineTask(), _training(), tmp_path / "b", seed=1, use_slam=True, resume=True, validation=rule)
    assert first.selected_epoch == second.selected_epoch
    assert first.selected_epoch == int(first.curves["val_metric"].idxmax()) + 1
    (a, _), (b, _) = load_model_state(tmp_path / "a"), load_model_state(tmp_path / "b")
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_gamma_auto_must_be_resolved_before_a_slam_fit(tmp_path):
    training = _training().model_copy(update={"gamma": "auto"})
    with pytest.raises(ParamsError, match="auto"):
        fit(LineTask(), training, tmp_path / "run", seed=0, use_slam=True)
    fit(LineTask(), training, tmp_path / "base", seed=0, use_slam=False)  # the baseline never weighs L_slam
