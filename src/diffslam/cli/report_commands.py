"""Commands for parameters, profiles, the ablations, the report notebooks and the README's results."""

from pathlib import Path
from typing import Annotated

import typer

from diffslam.atomic import atomic_write
from diffslam.cli.application import app
from diffslam.config import DEFAULT_PARAMS
from diffslam.config.defaults import is_current, render
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params, load_params
from diffslam.profiles import (
    PROFILES_DIR,
    apply_profile,
    available_profiles,
    effective_overlay,
    leaf_keys,
    load_profile,
)
from diffslam.reports.render import NOTEBOOKS, REPORTS, parse_parameters, render_report


@app.command("check-params")
def check_params(path: Annotated[Path, typer.Argument(help="Parameter file to validate.")] = DEFAULT_PARAMS) -> None:
    """Validate a parameter file: prints 'ok' or one line per unknown or wrong key."""
    load_params(path)
    typer.echo(f"{path}: ok")


params_app = typer.Typer(help="The parameter file from the params models.", no_args_is_help=True)
app.add_typer(params_app, name="params")


@params_app.command("defaults")
def params_defaults(
    out: Annotated[Path, typer.Option(help="Parameter file to write (or to check).")] = DEFAULT_PARAMS,
    check: Annotated[bool, typer.Option(help="Write nothing; an error when the file differs from what this "
                                             "command writes.")] = False,
) -> None:
    """Write params.yaml from the params models: every key at its default, each with its one-line comment."""
    if check:
        if not is_current(Params, out):
            raise ParamsError(f"{out}: not the models' defaults as `diffslam params defaults` writes them (stale, "
                              f"edited or at a profile); rewrite it with `diffslam params defaults --out {out}`")
        typer.echo(f"{out}: current")
        return
    text = render(Params)
    atomic_write(out, lambda tmp: tmp.write_text(text), in_place=True)
    typer.echo(f"{out}: written from the params models' defaults")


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
    gamma: Annotated[Path | None, typer.Option(help="The model's gamma-selection JSON, for `gamma: auto` in the "
                                                    "reference (metrics/gamma/<model>.json).")] = None,
    params: Annotated[Path, typer.Option("--params", help="Parameter file.")] = DEFAULT_PARAMS,
) -> None:
    """Train and evaluate the ablations of the `ablations` params section, one factor at a time."""
    import logging

    from diffslam.experiments.ablations.runner import run_ablations

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    results = run_ablations(load_params(params), out, models, gamma_path=gamma)
    typer.echo(results.groupby(["factor", "setting", "metric"], sort=False)["value"].mean().unstack().to_string())


@app.command("report")
def report(name: Annotated[str, typer.Argument(help="Notebook name under notebooks/ (e.g. table1_gndnet).")],
           parameter: Annotated[list[str] | None, typer.Option(
               "-p", "--parameter", help="NAME=VALUE for the notebook's parameters cell (repeatable).")] = None,
           notebooks: Annotated[Path, typer.Option(help="Folder of the report notebooks.")] = NOTEBOOKS,
           out_dir: Annotated[Path, typer.Option(help="Folder of the executed notebook and its HTML.")] = REPORTS,
           ) -> None:
    """Execute a report notebook with papermill (paths as -p parameters) and export it to HTML."""
    executed, html = render_report(name, parse_parameters(parameter or []), notebooks, out_dir)
    typer.echo(f"{name}: {executed}, {html}")


@app.command("readme-results")
def readme_results(readme: Annotated[Path, typer.Option(help="README to update in place.")] = Path("README.md"),
                   tables: Annotated[Path, typer.Option(help="Folder of the table files.")] = Path("tables"),
                   records: Annotated[Path, typer.Option(help="Folder of the per-seed records.")] = (
                       Path("metrics/records")),
                   trajectories: Annotated[Path, typer.Option(help="Folder of Table 3's trajectories.")] = (
                       Path("metrics/trajectories")),
                   detail: Annotated[Path, typer.Option(help="Markdown file for every table in full.")] = (
                       Path("docs/results.md"))) -> None:
    """Fill the README's results block (one line per table with its verdict) and write every table in full, ours
    beside the paper's with the verdicts' numbers, to `--detail`, from the table files (the declared ones)."""
    from diffslam.experiments import declared  # noqa: F401  (declares the tables)
    from diffslam.reports.readme import update_readme

    update_readme(readme, tables, records, trajectories, detail)
    typer.echo(f"{readme}, {detail}: results updated from {tables}")


@app.command("headline")
def headline(table: Annotated[Path, typer.Option(help="Table CSV (tables/<name>.csv).")],
             records: Annotated[Path, typer.Option(help="Its per-seed records CSV (metrics/records/<name>.csv).")],
             out: Annotated[Path, typer.Option(help="Headline metrics JSON to write.")]) -> None:
    """Write a table's small numbers-only headline (per dataset: each variant's primary metric, slam - baseline)
    for `dvc metrics show` and `dvc exp show`."""
    from diffslam.experiments import declared  # noqa: F401  (declares the tables: their primary metrics)
    from diffslam.inputs import refuse_inputs
    from diffslam.reports.headline import write_headline

    refuse_inputs({"--out": out}, [table, records])
    values = write_headline(table, records, out)
    typer.echo(f"{out}: {sum(len(v) for v in values.values())} values for {len(values)} dataset(s)")


@app.command("trajectory-plots")
def trajectory_plots(trajectories: Annotated[Path, typer.Option(help="Folder of <dataset>/<run>/<variant>.txt.")],
                     out: Annotated[Path, typer.Option(help="Folder for the <dataset>_<run>/<variant>.csv files.")]
                     ) -> None:
    """Write the KITTI pose files as x/y CSVs that `dvc plots` can draw."""
    from diffslam.reports.headline import write_trajectory_csvs

    typer.echo(f"{out}: {len(write_trajectory_csvs(trajectories, out))} trajectories")
