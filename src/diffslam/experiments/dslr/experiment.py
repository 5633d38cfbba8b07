"""DSLR's command-line entry points, registered as the `dslr` experiment: `diffslam train dslr-pretrain`
(stages 1-2), `train dslr` (stage 3, per variant), `train dslr-gamma` (stage 3's gamma on the validation
block), `evaluate dslr` (Tables 2, A1), `evaluate navigation`
(KISS-ICP on the translations, Table 3) and `figures dslr`.

Each command loads `Params` and unpacks it here: the pipeline functions receive the `dslr` section and the shared
sections they read (`range_images`, `slam`, `navigation`, `runtime`) or plain values (`data.root`), never the
whole `Params`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from diffslam.atomic import write_json
from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import Params, load_params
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
    log_to_stderr,
)
from diffslam.experiments.common.registry import Experiment, register

if TYPE_CHECKING:
    import pandas as pd

    from diffslam.experiments.common.flow import ModelSteps

DatasetOption = Annotated[str, typer.Option(help="carla64, ard16 or kitti.")]
ModelsOption = Annotated[Path, typer.Option(help="DSLR's models folder, <dataset>/<variant>/seed<k>/ (models/dslr).")]
MetricsOutOption = Annotated[Path, typer.Option(help="Metrics JSON to write.")]


def pretrain(dataset: DatasetOption, seed: SeedOption, out: RunOutOption,
             curves: Annotated[Path, typer.Option(help="Curves path: <stem>_autoencoder.csv and "
                                                  "<stem>_discriminator.csv are written beside it.")],
             resume: ResumeOption = False,
             timings: Annotated[Path | None, typer.Option(help="Wall-time path: <stem>_autoencoder.csv and "
                                                          "<stem>_discriminator.csv are written beside it.")] = None,
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """DSLR stages 1 (autoencoder) and 2 (pair discriminator), shared by both variants of a seed."""
    from diffslam.experiments.dslr.pipeline import pretrain as pretrain_stages

    log_to_stderr()
    p = load_params(params)
    pretrain_stages(p.dslr, p.range_images, p.slam, p.runtime, p.data.root, dataset, seed, out, curves, resume,
                    timings_path=timings)
    typer.echo(f"dslr {dataset} pretrain seed {seed}: models in {out}")


def train(dataset: DatasetOption, variant: VariantOption, seed: SeedOption,
          pretrained: Annotated[Path, typer.Option(help="Run folder of the stages 1-2 (dslr-pretrain).")],
          out: RunOutOption, curves: CurvesOption, gamma: GammaFileOption, resume: ResumeOption = False,
          timings: TimingsOption = None,
          paper_arch: Annotated[bool, typer.Option("--paper-arch", help="Train the paper's translator "
                                                   "(dslr.model.arch: paper) whatever params say (the "
                                                   "dslr_paper row of Tables 2 and A1).")] = False,
          params: ParamsOption = DEFAULT_PARAMS) -> None:
    """DSLR stage 3 (the translator: the adversarial dynamic encoder, or the masked inpainting one), with or
    without the SLAM loss."""
    from diffslam.experiments.dslr.pipeline import adversarial_steps, paper_params

    def steps_of(p: Params) -> ModelSteps:
        return adversarial_steps(paper_params(p.dslr) if paper_arch else p.dslr, p.range_images, p.slam, p.data.root,
                                 dataset, pretrained)

    commands.train(steps_of, variant, seed, out, curves, gamma, resume, timings, params)


def select_gamma(pretrained: Annotated[Path, typer.Option(help="CARLA-64's seed-0 stages 1-2 run folder.")],
                 out: GammaOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Choose stage 3's gamma over `dslr.training.gamma_grid` by the Chamfer distance on CARLA-64's validation
    block (seed 0, short schedule); writes the choice for `gamma: auto`."""
    from diffslam.experiments.dslr.gamma import gamma_steps

    def steps_of(p: Params) -> ModelSteps:
        return gamma_steps(p.dslr, p.range_images, p.slam, p.data.root, pretrained)

    commands.select_gamma(steps_of, out, params)


def evaluate(models: ModelsOption, out: MetricsOutOption, tables: TablesOption, records: RecordsOption,
             references: ReferencesOption = None, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Chamfer distance of every DSLR run on its test runs: the metrics JSON, Tables 2 and A1 (with the
    reference rows of `--references`)."""
    from diffslam.experiments.dslr.evaluation import chamfer_json, evaluate_dslr_chamfer, write_dslr_chamfer_tables

    def records_of(p: Params, folder: Path) -> pd.DataFrame:
        return evaluate_dslr_chamfer(p.dslr, p.range_images.preprocess, p.runtime, p.data.root, folder)

    commands.evaluate_chamfer(records_of, chamfer_json, write_dslr_chamfer_tables, "table2", models, out, tables,
                              records, references, params)


def references(out: ReferencesOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The reference predictors of Tables 2 and A1 (copy_input, mean_scan) as per-seed records (seed 0)."""
    from diffslam.experiments.dslr.references import dslr_reference_records

    def records_of(p: Params) -> pd.DataFrame:
        return dslr_reference_records(p.dslr, p.range_images.preprocess, p.navigation, p.data.root)

    commands.references(records_of, out, params)


def navigation(models: ModelsOption, out: MetricsOutOption,
               trajectories: Annotated[Path, typer.Option(help="Folder of the KITTI-format trajectories.")],
               tables: TablesOption, records: RecordsOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """KISS-ICP on DSLR's translations of each SLAM run (and on the raw dynamic and true static scans):
    the trajectories, the metrics JSON, Table 3."""
    from diffslam.experiments.dslr.navigation import navigate_dslr, write_navigation_table

    log_to_stderr()
    p = load_params(params)
    per_seed, reports = navigate_dslr(p.navigation, p.dslr, p.range_images.preprocess, p.runtime, p.data.root, models,
                                      trajectories)
    write_json(out, reports)
    typer.echo(write_navigation_table(per_seed, tables, records).to_string(index=False))


def figures(baseline: RunOption, slam: RunOption, out: SamplesOutOption, dataset: DatasetOption = "carla64",
            frames: FramesOption = 2, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Range images: dynamic input, DSLR's translations without and with the SLAM loss, true static."""
    from diffslam.experiments.dslr.figures import dslr_range_samples

    def samples(p: Params, run_dirs: dict[str, Path], path: Path, n: int) -> Path:
        return dslr_range_samples(p.dslr, p.range_images.preprocess, p.runtime, p.data.root, dataset, run_dirs,
                                  path, n)

    commands.figures(samples, baseline, slam, out, frames, params)


EXPERIMENT = register(Experiment("dslr", {
    "train": {"dslr-pretrain": pretrain, "dslr": train, "dslr-gamma": select_gamma},
    "evaluate": {"dslr": evaluate, "dslr-references": references, "navigation": navigation},
    "figures": {"dslr": figures}}))
