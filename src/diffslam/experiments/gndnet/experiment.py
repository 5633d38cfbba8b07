"""GndNet's command-line entry points, registered as the `gndnet` experiment: `diffslam train gndnet`,
`diffslam train gndnet-gamma` (gamma on the validation block), `diffslam evaluate gndnet` (and
`gndnet-gradient`, the soft/hard selection check), `table gndnet`, `figures gndnet`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import Params, load_params
from diffslam.experiments.common import commands
from diffslam.experiments.common.options import (
    CurvesOption,
    FramesOption,
    GammaFileOption,
    GammaOutOption,
    ParamsOption,
    ReferencesOption,
    ReferencesOutOption,
    ResumeOption,
    RunOption,
    RunOutOption,
    SamplesOutOption,
    SeedOption,
    TimingsOption,
    VariantOption,
    log_to_stderr,
)
from diffslam.experiments.common.paths import VARIANTS
from diffslam.experiments.common.registry import Experiment, register
from diffslam.results.records import load_records

if TYPE_CHECKING:
    import pandas as pd

    from diffslam.experiments.common.flow import ModelSteps


def train(variant: VariantOption, seed: SeedOption, out: RunOutOption, curves: CurvesOption, gamma: GammaFileOption,
          resume: ResumeOption = False, timings: TimingsOption = None, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Train GndNet on the training sequences of `gndnet.dataset`, with or without the SLAM loss."""
    from diffslam.experiments.gndnet.pipeline import gndnet_steps

    def steps_of(p: Params) -> ModelSteps:
        return gndnet_steps(p.gndnet, p.slam, p.data.root)

    commands.train(steps_of, variant, seed, out, curves, gamma, resume, timings, params)


def select_gamma(out: GammaOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Choose gamma over `gndnet.training.gamma_grid` by the MSE on `gndnet.val_sequences` (seed 0, short
    schedule); writes the choice for `gamma: auto`."""
    from diffslam.experiments.gndnet.pipeline import gndnet_steps

    def steps_of(p: Params) -> ModelSteps:
        return gndnet_steps(p.gndnet, p.slam, p.data.root)

    commands.select_gamma(steps_of, out, params)


def evaluate(run: RunOption, out: Annotated[Path, typer.Option(help="Metrics JSON to write.")],
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """GndNet's protocol (MSE, mIoU, precision, recall, frames) on the test split of `gndnet.dataset`."""
    from diffslam.experiments.gndnet.pipeline import evaluate_gndnet

    log_to_stderr()
    p = load_params(params)
    metrics = evaluate_gndnet(p.gndnet, p.runtime, p.data.root, run, out)["metrics"]
    typer.echo(" ".join(f"{k}={v:.4g}" for k, v in metrics.items()))


def gradient(out: Annotated[Path, typer.Option(help="JSON to write.")],
             windows: Annotated[int, typer.Option(help="Training windows to measure.")] = 4,
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """|dL_slam/d elevation| with soft and with hard (the paper's) non-ground selection."""
    from diffslam.experiments.gndnet.pipeline import slam_gradient_check

    log_to_stderr()
    p = load_params(params)
    result = slam_gradient_check(p.gndnet, p.slam, p.runtime, p.data.root, windows, out)
    for mode, value in result["selection"].items():
        typer.echo(f"{mode}: mean |dL_slam/dh| = {value['grad_norm_mean']:.4g}")


def table(metrics_dir: Annotated[Path, typer.Option(help="Folder of the runs' <variant>_seed<k>.json.")],
          out: Annotated[Path, typer.Option(help="Long-form table CSV.")],
          records: Annotated[Path, typer.Option(help="Per-seed records CSV.")],
          references: ReferencesOption = None, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Table 1 (GndNet with and without the SLAM loss) over the seeds `gndnet.seeds`, in the long form, with the
    reference rows of `--references`."""
    from diffslam.experiments.gndnet.pipeline import write_table1

    seeds = load_params(params).gndnet.seeds
    files = [metrics_dir / f"{variant}_seed{seed}.json" for variant in VARIANTS for seed in seeds]
    refs = None if references is None else load_records(references)
    typer.echo(write_table1(files, out, records, refs).to_string(index=False))


def references(out: ReferencesOutOption, params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The reference predictors of Table 1 (constant_elevation, ransac_plane) as per-seed records (seed 0)."""
    from diffslam.experiments.gndnet.references import gndnet_reference_records

    def records_of(p: Params) -> pd.DataFrame:
        return gndnet_reference_records(p.gndnet, p.data.root)

    commands.references(records_of, out, params)


def figures(baseline: RunOption, slam: RunOption, out: SamplesOutOption, frames: FramesOption = 2,
            params: ParamsOption = DEFAULT_PARAMS) -> None:
    """True against predicted elevation grids (without and with the SLAM loss) of the first test frames."""
    from diffslam.experiments.gndnet.figures import gndnet_elevation_samples

    def samples(p: Params, run_dirs: dict[str, Path], path: Path, n: int) -> Path:
        return gndnet_elevation_samples(p.gndnet, p.runtime, p.data.root, run_dirs, path, n)

    commands.figures(samples, baseline, slam, out, frames, params)


EXPERIMENT = register(Experiment("gndnet", {
    "train": {"gndnet": train, "gndnet-gamma": select_gamma},
    "evaluate": {"gndnet": evaluate, "gndnet-gradient": gradient, "gndnet-references": references},
    "table": {"gndnet": table}, "figures": {"gndnet": figures}}))
