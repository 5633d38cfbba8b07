"""AE_lidar's command-line entry points, registered as the `ae` experiment: `diffslam train ae`,
`diffslam train ae-gamma` (gamma on the validation block), `diffslam evaluate ae` (the Chamfer distance of
every run, Tables 4 and A2) and `diffslam figures ae`.

Each command loads `Params` and unpacks it here: the pipeline functions receive the `ae` section and the shared
sections they read (`range_images`, `slam`, `runtime`) or plain values (`data.root`), never the whole `Params`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import Params
from diffslam.experiments.common import commands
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
    TimingsOption,
    VariantOption,
)
from diffslam.experiments.common.registry import Experiment, register

if TYPE_CHECKING:
    import pandas as pd

    from diffslam.experiments.common.flow import ModelSteps


def train(variant: VariantOption, seed: SeedOption, out: RunOutOption, curves: CurvesOption, gamma: GammaFileOption,
          resume: ResumeOption = False, timings: TimingsOption = None,
          paper_arch: Annotated[bool, typer.Option("--paper-arch", help="Train the paper's autoencoder "
                                                   "(ae.model.arch: paper) whatever params say (the ae_paper "
                                                   "row of Tables 4 and A2).")] = False,
          params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Train AE_lidar on `ae.dataset`'s training blocks, with or without the SLAM loss."""
    from diffslam.experiments.ae.pipeline import ae_steps, paper_params

    def steps_of(p: Params) -> ModelSteps:
        return ae_steps(paper_params(p.ae) if paper_arch else p.ae, p.range_images, p.slam, p.data.root)

    commands.train(steps_of, variant, seed, out, curves, gamma, resume, timings, params)


def select_gamma(out: GammaOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Choose gamma over `ae.training.gamma_grid` by the Chamfer distance on the validation block (seed 0,
    short schedule); writes the choice for `gamma: auto`."""
    from diffslam.experiments.ae.pipeline import ae_steps

    def steps_of(p: Params) -> ModelSteps:
        return ae_steps(p.ae, p.range_images, p.slam, p.data.root)

    commands.select_gamma(steps_of, out, params)


def evaluate(runs: Annotated[Path, typer.Option(help="Folder of the runs, <variant>/seed<k>/ (models/ae/<dataset>).")],
             out: Annotated[Path, typer.Option(help="Metrics JSON to write.")], tables: TablesOption,
             records: RecordsOption, references: ReferencesOption = None,
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Chamfer distance of every AE_lidar run on runs 08-14: the metrics JSON, Tables 4 and A2 (with the
    reference rows of `--references`)."""
    from diffslam.experiments.ae.pipeline import chamfer_summary, evaluate_autoencoder, write_autoencoder_tables

    def records_of(p: Params, folder: Path) -> pd.DataFrame:
        return evaluate_autoencoder(p.ae, p.range_images.preprocess, p.runtime, p.data.root, folder)

    commands.evaluate_chamfer(records_of, chamfer_summary, write_autoencoder_tables, "table4", runs, out, tables,
                              records, references, params)


def references(out: ReferencesOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The reference predictors of Tables 4 and A2 (mean_scan, pooled_code) as per-seed records (seed 0)."""
    from diffslam.experiments.ae.references import ae_reference_records

    def records_of(p: Params) -> pd.DataFrame:
        return ae_reference_records(p.ae, p.range_images, p.data.root)

    commands.references(records_of, out, params)


def figures(baseline: RunOption, slam: RunOption, out: SamplesOutOption, frames: FramesOption = 2,
            params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Range images: the autoencoder's input and its reconstructions without and with the SLAM loss."""
    from diffslam.experiments.ae.figures import ae_range_samples

    def samples(p: Params, run_dirs: dict[str, Path], path: Path, n: int) -> Path:
        return ae_range_samples(p.ae, p.range_images.preprocess, p.dslr.model.mask_tolerance_m, p.runtime,
                                p.data.root, run_dirs, path, n)

    commands.figures(samples, baseline, slam, out, frames, params)


EXPERIMENT = register(Experiment("ae", {"train": {"ae": train, "ae-gamma": select_gamma},
                                        "evaluate": {"ae": evaluate, "ae-references": references},
                                        "figures": {"ae": figures}}))
