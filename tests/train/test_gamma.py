"""gamma chosen on validation: the selection rule, its file, `gamma: auto`, and a sweep on a toy task."""

from __future__ import annotations

import json
import math

import pytest
import torch
from torch import nn

from diffslam.config.training import OptimiserParams, TrainingParams
from diffslam.errors import DataError, ParamsError
from diffslam.train import fit, gamma_file, read_chosen_gamma, resolve_gamma, seed_everything, select_gamma, slam_epochs
from diffslam.train.gamma import selection_schedule, sweep_gamma


class BiasedLabelsTask:
    """Fit y = 3x - 1 from labels offset by +0.5; the 'slam' term (self-supervised) pulls the offset to -1,
    so the SLAM term carries information the labels lack and the validation error depends on gamma."""

    def __init__(self):
        self.model = nn.Linear(1, 1)
        self.x = torch.linspace(-1, 1, 32)[:, None]
        self.y = 3 * self.x - 1 + 0.5

    def batches(self, windows, generator):
        order = torch.randperm(32, generator=generator)
        return list(order.split(16 if windows else 8))

    def losses(self, batch, slam):
        terms = {"model": ((self.model(self.x[batch]) - self.y[batch]) ** 2).mean()}
        if slam:
            terms["slam"] = (self.model.bias + 1.0).pow(2).sum()
        return terms


def validation_mse(model: nn.Module) -> float:
    x = torch.linspace(-0.9, 0.9, 10)[:, None]
    with torch.no_grad():
        return float(((model(x) - (3 * x - 1)) ** 2).mean())


def test_select_gamma_picks_the_best_of_a_grid_on_a_toy_task(tmp_path):
    training = TrainingParams(epochs=6, warmup_epochs=0, slam_every=1, batch_size=8, slam_gradient="sum",
                              optimiser=OptimiserParams(name="adam", lr=0.05, weight_decay=0.0))

    def train_and_validate(gamma: float) -> float:
        seed_everything(0)
        task = BiasedLabelsTask()
        fit(task, training.model_copy(update={"gamma": gamma}), tmp_path / f"g{gamma}", seed=0, use_slam=True)
        return validation_mse(task.model)

    grid = [0.0, 0.01, 0.1, 1.0]
    out = gamma_file("toy", tmp_path / "metrics")
    choice = select_gamma(grid, train_and_validate, model="toy", metric_name="mse", out_path=out)
    assert len(set(choice.metric)) == len(choice.grid)  # the runs differ: the metric came from training with each gamma
    assert choice.chosen == choice.grid[choice.metric.index(min(choice.metric))]
    assert choice.chosen > 0 and choice.metric[0] > min(choice.metric)  # the informative SLAM term is chosen
    saved = json.loads(out.read_text())
    assert saved["grid"][:len(grid)] == grid and saved["chosen"] == choice.chosen
    assert "lowest validation mse" in saved["rule"]
    assert out == tmp_path / "metrics" / "gamma" / "toy.json"


def test_selection_rule_ties_nan_and_direction():
    values = {0.001: 3.0, 0.01: 1.0, 0.1: 1.0, 1.0: float("nan")}
    assert select_gamma(list(values), values.__getitem__, model="m").chosen == 0.01
    values[0.0001] = 2.0  # the decade below an edge choice is tried, and loses here
    best_high = select_gamma([0.001, 0.01, 0.1, 1.0], values.__getitem__, model="m", higher_is_better=True)
    assert best_high.chosen == 0.001 and best_high.extension == 0.0001 and best_high.edge == ""
    with pytest.raises(DataError, match="no gamma"):
        select_gamma([1.0, 2.0], lambda g: math.nan, model="m")
    with pytest.raises(ParamsError, match="distinct"):
        select_gamma([1.0, 1.0], lambda g: 0.0, model="m")


def test_an_edge_choice_tries_one_more_decade_beyond_the_edge(tmp_path):
    calls = []

    def falling(gamma: float) -> float:  # lower is better: the metric falls with gamma on every decade tried
        calls.append(gamma)
        return -math.log10(gamma)

    out = tmp_path / "g.json"
    up = select_gamma([0.0001, 0.01, 1.0], falling, model="m", out_path=out)
    assert calls == [0.0001, 0.01, 1.0, 10.0]  # one decade, not a walk to infinity
    assert up.chosen == 10.0 and up.extension == 10.0 and up.edge == "largest"
    assert json.loads(out.read_text())["grid"] == [0.0001, 0.01, 1.0, 10.0]
    calls.clear()
    down = select_gamma([0.0001, 0.01, 1.0], lambda g: -falling(g), model="m")
    assert calls == [0.0001, 0.01, 1.0, 0.00001] and down.chosen == 0.00001 and down.edge == "smallest"
    assert down.grid == [0.00001, 0.0001, 0.01, 1.0] and down.metric == sorted(down.metric)
    inside = select_gamma([0.0, 0.1, 1.0], {0.0: 2.0, 0.1: 1.0, 1.0: 3.0}.__getitem__, model="m")
    assert inside.extension is None and inside.edge == "" and inside.grid == [0.0, 0.1, 1.0]
    off = select_gamma([0.0, 0.1], {0.0: 1.0, 0.1: 3.0}.__getitem__, model="m")
    assert off.extension is None and off.edge == "smallest"  # gamma = 0 wins: no decade below it


def test_gamma_auto_reads_the_chosen_value(tmp_path):
    path = gamma_file("ae", tmp_path)
    auto = TrainingParams(gamma="auto")
    with pytest.raises(DataError, match="no gamma-selection file"):
        resolve_gamma(auto, path)
    select_gamma([0.01, 0.1], {0.01: 2.0, 0.1: 1.0, 1.0: 1.5}.__getitem__, model="ae", out_path=path)
    assert resolve_gamma(auto, path).gamma == 0.1 == read_chosen_gamma(path)
    assert resolve_gamma(TrainingParams(gamma=0.5), path).gamma == 0.5  # a number overrides the file
    path.write_text("{}")
    with pytest.raises(DataError, match="not a gamma-selection file"):
        read_chosen_gamma(path)


def test_selection_schedule_is_one_slam_epoch_then_a_model_only_one_at_the_first_slam_epochs_lr():
    training = TrainingParams(epochs=25, warmup_epochs=12, slam_every=4,
                              optimiser=OptimiserParams(name="adam", lr=0.004, lr_step_epochs=8, lr_decay=0.5))
    short = selection_schedule(training, 0.01)
    assert short.gamma == 0.01 and short.epochs == 2
    assert slam_epochs(short, True, last_model_only=True) == [1]  # epoch 2 (the last) is model-only
    assert short.optimiser.lr == pytest.approx(0.004 * 0.5)  # epoch 16 of the full schedule: one decay step


def test_sweep_gamma_trains_the_warm_up_once_and_branches_every_gamma_from_it(tmp_path):
    training = TrainingParams(epochs=6, warmup_epochs=3, slam_every=1, batch_size=8, slam_gradient="sum",
                              gamma_grid=[0.0, 0.1, 1.0], optimiser=OptimiserParams(name="adam", lr=0.05,
                                                                                    weight_decay=0.0))
    built, starts = [], []

    def build():
        built.append(BiasedLabelsTask())
        return built[-1]

    def validate(model):
        return validation_mse(model)

    original = BiasedLabelsTask.batches

    def recording(self, windows, generator):  # the bias at the start of each per-gamma run's first epoch
        if windows:
            starts.append(float(self.model.bias.detach()))
        return original(self, windows, generator)

    BiasedLabelsTask.batches = recording
    try:
        choice = sweep_gamma(build, training, validate, model="toy", out_path=tmp_path / "toy.json",
                             metric_name="mse", work_dir=tmp_path / "runs")
    finally:
        BiasedLabelsTask.batches = original
    assert len(built) == 1 and (tmp_path / "runs" / "warmup" / "model.pt").is_file()
    assert len(starts) == 3 and len(set(starts)) == 1  # every gamma starts from the same warmed-up weights
    assert choice.chosen == choice.grid[choice.metric.index(min(choice.metric))] and choice.chosen > 0
    assert json.loads((tmp_path / "toy.json").read_text())["grid"] == [0.0, 0.1, 1.0]


def test_a_sweep_over_two_workers_gives_the_metrics_of_one_after_the_other(tmp_path):
    """Each gamma runs in a fork taken from the warm state: the validation metrics are the same bits whichever
    gammas run beside it."""
    training = TrainingParams(epochs=5, warmup_epochs=2, slam_every=1, batch_size=8, slam_gradient="sum",
                              gamma_grid=[0.0, 0.1, 1.0, 3.0],
                              optimiser=OptimiserParams(name="adam", lr=0.05, weight_decay=0.0))
    choices = [sweep_gamma(BiasedLabelsTask, training, validation_mse, model="toy", metric_name="mse", out_path=None,
                           work_dir=tmp_path / f"workers{n}", workers=n) for n in (1, 2)]
    assert choices[0].metric == choices[1].metric and choices[0].chosen == choices[1].chosen
    assert len(set(choices[0].metric)) > 1  # the gammas train differently: equal lists are not trivially equal
    assert all((tmp_path / "workers2" / f"gamma_{g:g}" / "model.pt").is_file() for g in training.gamma_grid)
