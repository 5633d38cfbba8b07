"""Commands for parameters, profiles and reports."""

from pathlib import Path
from typing import Annotated

import typer

from diffslam.cli.app import app
from diffslam.config import DEFAULT_PARAMS, load_params
from diffslam.config.profiles import (
    PROFILES_DIR,
    apply_profile,
    available_profiles,
    effective_overlay,
    leaf_keys,
    load_profile,
)


@app.command("check-params")
def check_params(path: Annotated[Path, typer.Argument(help="Parameter file to validate.")] = DEFAULT_PARAMS) -> None:
    """Validate a parameter file: prints 'ok' or one line per unknown or wrong key."""
    load_params(path)
    typer.echo(f"{path}: ok")


profile_app = typer.Typer(help="Profiles: named overlays of params.yaml (smoke, default, paper).", no_args_is_help=True)
app.add_typer(profile_app, name="profile")


@profile_app.command("list")
def profile_list(profiles_dir: Annotated[Path, typer.Option(help="Folder of profile files.")] = PROFILES_DIR) -> None:
    """Print the names of the available profiles."""
    for name in available_profiles(profiles_dir):
        typer.echo(name)


@profile_app.command("show")
def profile_show(name: Annotated[str, typer.Argument(help="Profile name (or a path to a YAML file).")],
                 profiles_dir: Annotated[Path, typer.Option(help="Folder of profile files.")] = PROFILES_DIR) -> None:
    """Print every params key that applying the profile sets, dotted, with its value."""
    for key, value in leaf_keys(effective_overlay(name, profiles_dir)).items():
        typer.echo(f"{key} = {value}")


@profile_app.command("apply")
def profile_apply(name: Annotated[str, typer.Argument(help="Profile name (or a path to a YAML file).")],
                  params: Annotated[Path, typer.Option(help="Parameter file to update in place.")] = DEFAULT_PARAMS,
                  profiles_dir: Annotated[Path, typer.Option(help="Folder of profile files.")] = PROFILES_DIR) -> None:
    """Set the profile's values in params.yaml (comments and other keys kept); `dvc repro` then runs that scale."""
    apply_profile(name, params, profiles_dir)
    count = len(leaf_keys(load_profile(name, profiles_dir)))
    typer.echo(f"{params}: applied profile '{name}' ({count} keys of its own, the other profiles' keys at defaults)")


@app.command("ablate")
def ablate(
    out: Annotated[Path, typer.Option(help="Results CSV (factor, key, setting, is_default, seed, metric, value).")] = (
        Path("metrics/ablations.csv")),
    models: Annotated[Path, typer.Option(help="Folder for the ablation runs' models.")] = Path("models/ablations"),
    params: Annotated[Path, typer.Option("--params", help="Parameter file.")] = DEFAULT_PARAMS,
) -> None:
    """Train and evaluate the ablations of the `ablations` params section, one factor at a time."""
    import logging

    from diffslam.experiments.ablations import run_ablations

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    results = run_ablations(load_params(params), out, models)
    typer.echo(results.groupby(["factor", "setting", "metric"], sort=False)["value"].mean().unstack().to_string())


figures_app = typer.Typer(help="Figure samples for the reports, from trained models (a pipeline stage).",
                          no_args_is_help=True)
app.add_typer(figures_app, name="figures")
RunOption = Annotated[Path, typer.Option(help="Run folder of the trained model.")]
OutOption = Annotated[Path, typer.Option(help="The .npz file to write.")]
FramesOption = Annotated[int, typer.Option(help="Test frames to sample.")]


def _log_info() -> None:
    import logging

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


@figures_app.command("gndnet")
def figures_gndnet(baseline: RunOption, slam: RunOption, out: OutOption, frames: FramesOption = 2,
                   params: Annotated[Path, typer.Option("--params", help="Parameter file.")] = DEFAULT_PARAMS) -> None:
    """True against predicted elevation grids (without and with the SLAM loss) of the first test frames."""
    from diffslam.reports.samples import gndnet_elevation_samples

    _log_info()
    gndnet_elevation_samples(load_params(params), {"baseline": baseline, "slam": slam}, out, frames)


@figures_app.command("dslr")
def figures_dslr(baseline: RunOption, slam: RunOption, out: OutOption, dataset: str = "carla64",
                 frames: FramesOption = 2,
                 params: Annotated[Path, typer.Option("--params", help="Parameter file.")] = DEFAULT_PARAMS) -> None:
    """Range images: dynamic input, DSLR's translations without and with the SLAM loss, true static."""
    from diffslam.reports.samples import dslr_range_samples

    _log_info()
    dslr_range_samples(load_params(params), dataset, {"baseline": baseline, "slam": slam}, out, frames)


@figures_app.command("ae")
def figures_ae(baseline: RunOption, slam: RunOption, out: OutOption, frames: FramesOption = 2,
               params: Annotated[Path, typer.Option("--params", help="Parameter file.")] = DEFAULT_PARAMS) -> None:
    """Range images: the autoencoder's input and its reconstructions without and with the SLAM loss."""
    from diffslam.reports.samples import ae_range_samples

    _log_info()
    ae_range_samples(load_params(params), {"baseline": baseline, "slam": slam}, out, frames)


@app.command("readme-results")
def readme_results(readme: Annotated[Path, typer.Option(help="README to update in place.")] = Path("README.md"),
                   tables: Annotated[Path, typer.Option(help="Folder of the table files.")] = Path("tables"),
                   records: Annotated[Path, typer.Option(help="Folder of the per-seed records.")] = (
                       Path("metrics/records"))) -> None:
    """Fill the README's Results block from the table files (ours beside the paper's, with the verdicts)."""
    from diffslam.reports.readme import update_readme

    update_readme(readme, tables, records)
    typer.echo(f"{readme}: results updated from {tables}")
