"""The toy experiment's command-line entry points, registered as the `toy` experiment: `diffslam train toy`
(one seed's constants) and `diffslam evaluate toy` (its table and records)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import load_params
from diffslam.experiments.common.options import ParamsOption, SeedOption
from diffslam.experiments.common.paths import VARIANTS, run_dir
from diffslam.experiments.common.registry import Experiment, register


def train(seed: SeedOption, runs: Annotated[Path, typer.Option(help="Folder of the runs to write: "
                                                             "<variant>/seed<k>/ (models/toy).")],
          params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Fit the toy's constants of one seed, both variants at once (each takes moments): without its "SLAM"
    variant the mean, with it the median."""
    from diffslam.experiments.toy.pipeline import train_toy

    p = load_params(params)
    for variant in VARIANTS:
        constant = train_toy(p.toy, variant, seed, run_dir(runs, variant, seed))
        typer.echo(f"toy {variant} seed {seed}: constant {constant:.4f}")


def evaluate(runs: Annotated[Path, typer.Option(help="Folder of the runs, <variant>/seed<k>/ (models/toy).")],
             table: Annotated[Path, typer.Option(help="The table CSV to write.")],
             records: Annotated[Path, typer.Option(help="The table's per-seed records CSV to write.")],
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The test MSE of every toy run and of the zero guess: its table and records."""
    from diffslam.experiments.toy.pipeline import evaluate_toy

    evaluate_toy(load_params(params).toy, runs, table, records)
    typer.echo(f"toy: {table}")


EXPERIMENT = register(Experiment("toy", {"train": {"toy": train}, "evaluate": {"toy": evaluate}}))
