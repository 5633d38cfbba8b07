"""AE_lidar's command-line entry points, registered as the `ae` experiment: `diffslam train ae`,
`diffslam train ae-gamma` (gamma on the validation block), `diffslam evaluate ae` (the Chamfer distance of
every run, Tables 4 and A2) and `diffslam figures ae`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from diffslam.atomic import write_json
from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.common.options import (
    CurvesOption,
    FramesOption,
    GammaFileOption,
    GammaOutOption,
    ParamsOption,
    RecordsOption,
    ReferencesOption,
    ReferencesOutOption,
    ResumeOption,
    RunOption,
    RunOutOption,
    SamplesOutOption,
    SeedOption,
    TablesOption,
    VariantOption,
    log_to_stderr,
)
from diffslam.experiments.common.paths import check_variant
from diffslam.experiments.common.registry import Experiment, register
from diffslam.params import load_params
from diffslam.results.records import with_references, write_records


def train(variant: VariantOption, seed: SeedOption, out: RunOutOption, curves: CurvesOption, gamma: GammaFileOption,
          resume: ResumeOption = False, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Train AE_lidar on `ae.dataset`'s training blocks, with or without the SLAM loss."""
    from diffslam.experiments.ae.pipeline import train_autoencoder

    log_to_stderr()
    train_autoencoder(load_params(params), check_variant(variant), seed, out, curves, resume, gamma_path=gamma)
    typer.echo(f"ae {variant} seed {seed}: model in {out}")


def select_gamma(out: GammaOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Choose gamma over `ae.training.gamma_grid` by the Chamfer distance on the validation block (seed 0,
    short schedule); writes the choice for `gamma: auto`."""
    from diffslam.experiments.ae.pipeline import select_ae_gamma

    log_to_stderr()
    choice = select_ae_gamma(load_params(params), out)
    typer.echo(f"ae: validation {choice.metric_name} {dict(zip(choice.grid, choice.metric, strict=True))}; "
               f"chosen gamma {choice.chosen:g} (in {out})")


def evaluate(runs: Annotated[Path, typer.Option(help="Folder of the runs, <variant>/seed<k>/ (models/ae/<dataset>).")],
             out: Annotated[Path, typer.Option(help="Metrics JSON to write.")], tables: TablesOption,
             records: RecordsOption, references: ReferencesOption = None,
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Chamfer distance of every AE_lidar run on runs 08-14: the metrics JSON, Tables 4 and A2 (with the
    reference rows of `--references`)."""
    from diffslam.experiments.ae.pipeline import chamfer_summary, evaluate_autoencoder, write_autoencoder_tables

    log_to_stderr()
    per_seed = evaluate_autoencoder(load_params(params), runs)
    write_json(out, chamfer_summary(per_seed))
    rows = with_references(per_seed, references)
    typer.echo(write_autoencoder_tables(rows, tables, records)["table4"].to_string(index=False))


def references(out: ReferencesOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The reference predictors of Tables 4 and A2 (mean_scan, pooled_code) as per-seed records (seed 0)."""
    from diffslam.experiments.ae.references import ae_reference_records

    log_to_stderr()
    rows = ae_reference_records(load_params(params))
    write_records(rows, out)
    typer.echo(rows.to_string(index=False))


def figures(baseline: RunOption, slam: RunOption, out: SamplesOutOption, frames: FramesOption = 2,
            params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Range images: the autoencoder's input and its reconstructions without and with the SLAM loss."""
    from diffslam.experiments.ae.figures import ae_range_samples

    log_to_stderr()
    ae_range_samples(load_params(params), {"baseline": baseline, "slam": slam}, out, frames)


EXPERIMENT = register(Experiment("ae", {"train": {"ae": train, "ae-gamma": select_gamma},
                                        "evaluate": {"ae": evaluate, "ae-references": references},
                                        "figures": {"ae": figures}}))
