"""The toy experiment's steps in the experiment flow and its commands, registered as the `toy` experiment:
`diffslam train toy` (one run), `diffslam train toy-gamma` (gamma on the validation split), `diffslam evaluate
toy` (its table and records).

The model is one learnt constant; L_model is its squared error to a batch of the training split's values, and
the "SLAM" variant adds gamma times its squared distance to a reference cached in the run folder before training
(the training split's median), as a real model's SLAM term compares with cached reference trajectories. Numbers
only, on the CPU: each stage runs in moments, its process start-up aside.
"""

# Imports sorted as in the clone's src/, where this module runs; here, outside any source root, ruff would take
# this package for a third-party one.
# ruff: noqa: I001
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.common import commands
from diffslam.experiments.common.options import (
    CurvesOption,
    GammaFileOption,
    GammaOutOption,
    ParamsOption,
    ResumeOption,
    RunOutOption,
    SeedOption,
    TimingsOption,
    VariantOption,
)
from diffslam.experiments.common.paths import VARIANTS, run_dir
from diffslam.experiments.common.registry import Experiment, register
from diffslam.experiments.catalogue import Params, load_params

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd
    import torch

    from diffslam.experiments.common.flow import ModelSteps
    from diffslam.experiments.toy import ToyParams

LEVEL = 2.0
"""The series' level, which the constant should find."""
SPLIT_SEEDS = {"train": 0, "val": 1, "test": 2}
REFERENCE_FILE = "reference.json"


def series(toy: ToyParams, split: str) -> np.ndarray:
    """The synthetic series of a split ('train', 'val' or 'test'), the same on every run: `toy.samples` values."""
    import numpy as np

    rng = np.random.default_rng(SPLIT_SEEDS[split])
    return LEVEL + toy.noise * rng.standard_normal(toy.samples)


class ToyTask:
    """The flow's `TrainTask` of the toy: `model` holds the constant (`model.level`, shape (1,))."""

    def __init__(self, values: np.ndarray, batch_size: int, device: torch.device):
        import torch

        self.model = torch.nn.Module()
        self.model.level = torch.nn.Parameter(torch.zeros(1, dtype=torch.float64, device=device))
        self.values = torch.as_tensor(values, device=device)
        self.batch_size = batch_size
        self.reference: torch.Tensor | None = None

    def prepare_references(self, path: Path | None = None) -> None:
        """Compute the SLAM term's reference, the training split's median, and keep it; cache it in `path` (JSON)
        when given (a training run's folder; the gamma sweep gives none)."""
        import torch

        median = float(self.values.median())
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({"median": median}))
        self.reference = torch.tensor(median, dtype=torch.float64, device=self.values.device)

    def batches(self, windows: bool, generator: torch.Generator):
        import torch

        yield from torch.randperm(len(self.values), generator=generator).split(self.batch_size)

    def losses(self, batch: torch.Tensor, slam: bool) -> dict[str, torch.Tensor]:
        terms = {"model": ((self.values[batch] - self.model.level) ** 2).mean()}
        if slam:
            terms["slam"] = ((self.model.level - self.reference) ** 2).sum()
        return terms


def toy_steps(toy: ToyParams) -> ModelSteps:
    """The toy's part of the experiment flow."""
    from diffslam.experiments.common.flow import ModelSteps

    def build(device: torch.device) -> tuple[ToyTask, dict]:
        return ToyTask(series(toy, "train"), toy.training.batch_size, device), {"samples": toy.samples}

    def validation(task: ToyTask, meta: dict, device: torch.device):
        values = series(toy, "val")
        return lambda model: float(((values - float(model.level)) ** 2).mean())

    return ModelSteps(name="toy", label="toy", training=toy.training, build_task=build, references=REFERENCE_FILE,
                      validation=validation, metric_name="mse")


def evaluate_toy(toy: ToyParams, runs: Path, table_path: Path, records_path: Path) -> pd.DataFrame:
    """The test MSE of every run under `runs/<variant>/seed<k>/` and of the zero guess: its table and records."""
    import numpy as np
    import pandas as pd

    from diffslam.experiments.toy.tables import TABLES
    from diffslam.results.records import RECORD_COLUMNS, write_results
    from diffslam.train import load_model_state

    test = series(toy, "test")
    rows = [("zero_guess", 0, 0.0)]
    for variant in VARIANTS:
        for seed in toy.seeds:
            state, _ = load_model_state(run_dir(runs, variant, seed), "cpu")
            rows.append((variant, seed, float(state["level"])))
    records = pd.DataFrame([("tableZ", "synthetic", "0", "mse", variant, seed, float(np.mean((test - c) ** 2)))
                            for variant, seed, c in rows], columns=RECORD_COLUMNS)
    return write_results(records, table_path, records_path, TABLES)


def train(variant: VariantOption, seed: SeedOption, out: RunOutOption, curves: CurvesOption, gamma: GammaFileOption,
          resume: ResumeOption = False, timings: TimingsOption = None, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Fit the toy's constant, with or without its "SLAM" term."""

    def steps_of(p: Params) -> ModelSteps:
        return toy_steps(p.toy)

    commands.train(steps_of, variant, seed, out, curves, gamma, resume, timings, params)


def select_gamma(out: GammaOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Choose gamma over `toy.training.gamma_grid` by the MSE on the validation split."""

    def steps_of(p: Params) -> ModelSteps:
        return toy_steps(p.toy)

    commands.select_gamma(steps_of, out, params)


def evaluate(runs: Annotated[Path, typer.Option(help="Folder of the runs, <variant>/seed<k>/ (models/toy).")],
             table: Annotated[Path, typer.Option(help="The table CSV to write.")],
             records: Annotated[Path, typer.Option(help="The table's per-seed records CSV to write.")],
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The test MSE of every toy run and of the zero guess: its table and records."""
    evaluate_toy(load_params(params).toy, runs, table, records)
    typer.echo(f"toy: {table}")


EXPERIMENT = register(Experiment("toy", {"train": {"toy": train, "toy-gamma": select_gamma},
                                         "evaluate": {"toy": evaluate}}))
