"""The experiment flow on a fake model: each step of a training run, in order, and the gamma sweep's lazily
built validation metric. Each step leaves a trace the tests check, so dropping or reordering one fails."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from torch import nn

from diffslam.config.runtime import RuntimeParams
from diffslam.config.training import OptimiserParams, TrainingParams
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.common.flow import ModelSteps, select_gamma, train_run
from diffslam.train import load_model_state, seed_everything

RUNTIME = RuntimeParams(device="cpu")


class LineTask:
    """y = 3x - 1; 'slam' pulls the output bias to 0. Records `prepare_references` in the shared `events`."""

    def __init__(self, events: list):
        self.events = events
        self.model = nn.Linear(1, 1)
        self.x = torch.linspace(-1, 1, 16)[:, None]

    def batches(self, windows, generator):
        order = torch.randperm(16, generator=generator)
        return [order[:8], order[8:]]

    def losses(self, batch, slam):
        terms = {"model": ((self.model(self.x[batch]) - (3 * self.x[batch] - 1)) ** 2).mean()}
        if slam:
            terms["slam"] = self.model.bias.pow(2).sum()
        return terms

    def prepare_references(self, path=None):
        self.events.append(("references", path, path is not None and path.parent.joinpath("model.pt").exists()))


def fake_steps(events: list, gamma="auto") -> ModelSteps:
    """A model whose steps say when they ran: build (with the first draw of the torch seed it was built under),
    validation builder, after-fit (with whether `fit` had written the final model)."""
    training = TrainingParams(epochs=4, warmup_epochs=1, slam_every=2, gamma=gamma, gamma_grid=[0.1, 1.0],
                              batch_size=8, optimiser=OptimiserParams(lr=0.05, lr_step_epochs=2, lr_decay=0.5))

    def build(device):
        events.append(("build", float(torch.rand(1)), str(device)))
        return LineTask(events), {"model": "line", "variant": None, "size": 1}

    def validation(task, meta, device):
        events.append(("validation", meta["size"]))
        return lambda model: float(model.bias.detach().abs())

    def after_fit(task, meta, out, variant, seed):
        events.append(("after_fit", variant, seed, (out / "model.pt").is_file(), "gamma" in meta))

    return ModelSteps(name="line", label="line", training=training, build_task=build, references="refs.npz",
                      validation=validation, metric_name="bias", after_fit=after_fit)


def seeded_draw(seed: int) -> float:
    seed_everything(seed)
    return float(torch.rand(1))


def test_slam_run_reads_the_gamma_file_seeds_builds_prepares_references_fits_then_finishes(tmp_path):
    gamma = tmp_path / "gamma.json"
    gamma.write_text(json.dumps({"chosen": 0.25}))
    events: list = []
    out = tmp_path / "run"
    result = train_run(fake_steps(events), RUNTIME, "slam", 3, out, gamma_path=gamma)
    assert events == [("build", seeded_draw(3), "cpu"), ("references", out / "refs.npz", False),
                      ("after_fit", "slam", 3, True, False)]
    meta = load_model_state(out)[1]
    assert meta["gamma"] == 0.25 and meta["use_slam"] and meta["seed"] == 3
    assert list(meta)[:3] == ["model", "variant", "size"] and meta["variant"] == "slam"  # keys keep their place
    assert result.curves["slam"].sum() > 0 and (out / "curves.csv").is_file()


def test_baseline_run_needs_no_gamma_file_and_prepares_no_references(tmp_path):
    events: list = []
    out = tmp_path / "run"
    train_run(fake_steps(events), RUNTIME, "baseline", 1, out, curves_path=tmp_path / "c.csv",
              gamma_path=tmp_path / "none.json")
    assert events == [("build", seeded_draw(1), "cpu"), ("after_fit", "baseline", 1, True, False)]
    meta = load_model_state(out)[1]
    assert meta["gamma"] == "auto" and not meta["use_slam"] and (tmp_path / "c.csv").is_file()


def test_run_checks_the_variant_and_the_gamma_file_before_building(tmp_path):
    events: list = []
    with pytest.raises(ParamsError, match="slamm"):
        train_run(fake_steps(events), RUNTIME, "slamm", 0, tmp_path / "run")
    with pytest.raises(DataError, match="no gamma-selection file"):
        train_run(fake_steps(events), RUNTIME, "slam", 0, tmp_path / "run", gamma_path=tmp_path / "none.json")
    assert events == []


def test_gamma_sweep_builds_the_task_then_its_metric_once(tmp_path):
    events: list = []
    out = tmp_path / "gamma" / "line.json"
    choice = select_gamma(fake_steps(events, gamma=0.5), RUNTIME, out)
    assert [e[0] for e in events] == ["build", "references", "validation"]
    assert events[0][1] == seeded_draw(0) and events[1][1] is None  # built under seed 0; references not cached
    written = json.loads(Path(out).read_text())
    assert written["model"] == "line" and written["metric_name"] == "bias" and written["chosen"] == choice.chosen
    assert len(written["grid"]) == 3  # the decade beyond the edge winner too


def test_gamma_sweep_needs_a_validation_metric(tmp_path):
    steps = fake_steps([])
    bare = ModelSteps(steps.name, steps.label, steps.training, steps.build_task, steps.references)
    with pytest.raises(ParamsError, match="no validation metric"):
        select_gamma(bare, RUNTIME, tmp_path / "g.json")
