"""The bodies of the commands every experiment has: training a run and gamma selection (the experiment flow,
`diffslam.experiments.common.flow`, on the model's `ModelSteps`), the reference predictors' records, the
Chamfer evaluation into tables, and the figure samples.

Each experiment's `experiment.py` keeps the typer signature of its commands (their options are the stage's
inputs and outputs, and their help names the experiment's own keys) and imports its pipeline function inside
the command, so that `diffslam --help` stays light; it then hands that function to one of these (which import
the flow, and with it torch, when they run, for the same reason).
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

    from diffslam.experiments.common.flow import ModelSteps


def train(steps_of: Callable[[Params], ModelSteps], variant: str, seed: int, out: Path, curves: Path, gamma: Path,
          resume: bool, timings: Path | None, params: Path) -> None:
    """Train the run `variant`/`seed` of the model whose steps `steps_of(params)` gives into the run folder `out`
    (`flow.train_run`: curves to `curves`, wall times to `timings`, `gamma: auto` from the file `gamma`) and
    print its epochs and last loss."""
    from diffslam.experiments.common.flow import train_run

    log_to_stderr()
    p = load_params(params)
    steps = steps_of(p)
    result = train_run(steps, p.runtime, variant, seed, out, curves_path=curves, timings_path=timings,
                       resume=resume, gamma_path=gamma)
    last = f", last loss_total {result.curves['loss_total'].iloc[-1]:.4g}" if len(result.curves) else ""
    typer.echo(f"{steps.label} {variant} seed {seed}: {len(result.curves)} epochs{last}; model in {out}")


def select_gamma(steps_of: Callable[[Params], ModelSteps], out: Path, params: Path) -> None:
    """Run the gamma sweep (`flow.select_gamma`) of the model whose steps `steps_of(params)` gives, writing its
    choice to `out`, and print the validation metric per gamma and the chosen one."""
    from diffslam.experiments.common.flow import select_gamma as sweep

    log_to_stderr()
    p = load_params(params)
    steps = steps_of(p)
    choice = sweep(steps, p.runtime, out)
    typer.echo(f"{steps.name}: validation {choice.metric_name} {dict(zip(choice.grid, choice.metric, strict=True))}; "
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
