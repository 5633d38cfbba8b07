"""The bodies of the commands every experiment has: gamma selection, the reference predictors' records, the
Chamfer evaluation into tables, and the figure samples.

Each experiment's `experiment.py` keeps the typer signature of its commands (their options are the stage's
inputs and outputs, and their help names the experiment's own keys) and imports its pipeline function inside
the command, so that `diffslam --help` stays light; it then hands that function to one of these.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from diffslam.atomic import write_json
from diffslam.experiments.catalogue import Params, load_params
from diffslam.experiments.common.options import log_to_stderr
from diffslam.results.records import with_references, write_records

if TYPE_CHECKING:
    import pandas as pd

    from diffslam.train.gamma import GammaChoice


def select_gamma(name: str, select: Callable[[Params, Path], GammaChoice], out: Path, params: Path) -> None:
    """Run `select(params, out)` (a sweep over the experiment's gamma grid that writes its choice to `out`) and
    print the validation metric per gamma and the chosen one."""
    log_to_stderr()
    choice = select(load_params(params), out)
    typer.echo(f"{name}: validation {choice.metric_name} {dict(zip(choice.grid, choice.metric, strict=True))}; "
               f"chosen gamma {choice.chosen:g} (in {out})")


def references(records_of: Callable[[Params], pd.DataFrame], out: Path, params: Path) -> None:
    """Write the reference predictors' per-seed records `records_of(params)` to `out` and print them."""
    log_to_stderr()
    rows = records_of(load_params(params))
    write_records(rows, out)
    typer.echo(rows.to_string(index=False))


def evaluate_chamfer(evaluate: Callable[[Params, Path], pd.DataFrame], summary: Callable[[pd.DataFrame], dict],
                     write_tables: Callable[[pd.DataFrame, Path, Path], Mapping[str, pd.DataFrame]], first: str,
                     runs: Path, out: Path, tables: Path, records: Path, references: Path | None,
                     params: Path) -> None:
    """Evaluate every run under `runs` (`evaluate` -> per-seed records), write `summary` of them as the metrics
    JSON `out`, then the experiment's tables (`write_tables`) from them and the reference rows of `references`
    (a records CSV, or None), and print the table `first`."""
    log_to_stderr()
    per_seed = evaluate(load_params(params), runs)
    write_json(out, summary(per_seed))
    rows = with_references(per_seed, references)
    typer.echo(write_tables(rows, tables, records)[first].to_string(index=False))


def figures(samples: Callable[[Params, dict[str, Path], Path, int], object], baseline: Path, slam: Path, out: Path,
            frames: int, params: Path) -> None:
    """Write figure samples of the first `frames` test frames from the baseline and SLAM runs to `out`."""
    log_to_stderr()
    samples(load_params(params), {"baseline": baseline, "slam": slam}, out, frames)
