"""Commands for DSLR and the LiDAR autoencoder (AE_lidar), navigation with KISS-ICP, and their tables.

Added to the `diffslam train` / `diffslam evaluate` groups of `diffslam.cli.train_commands`:
`train ae`, `train dslr-pretrain` (DSLR stages 1-2), `train dslr` (stage 3, per variant), `evaluate ae`
(Tables 4, A2), `evaluate dslr` (Tables 2, A1), `evaluate navigation` (Table 3, trajectories).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from diffslam.atomic import write_json
from diffslam.cli.train_commands import evaluate_app, train_app
from diffslam.config import DEFAULT_PARAMS, load_params
from diffslam.errors import ParamsError

ParamsOption = Annotated[Path, typer.Option("--params", help="Parameter file.")]
ModelsOption = Annotated[Path, typer.Option(help="Run folders root (<root>/<model>/<dataset>/<variant>/seed<k>/).")]
MetricsOption = Annotated[Path, typer.Option(help="Root of metrics (curves, JSON, records, trajectories).")]
TablesOption = Annotated[Path, typer.Option(help="Folder of the table CSVs.")]
VariantOption = Annotated[str, typer.Option(help="baseline (L_model only) or slam (L_model + gamma * L_slam).")]
SeedOption = Annotated[int, typer.Option(help="Run seed (initial weights, shuffling).")]
ResumeOption = Annotated[bool, typer.Option(help="Continue after the last checkpoint.")]


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


def _variant(variant: str) -> str:
    if variant not in ("baseline", "slam"):
        raise ParamsError(f"--variant: '{variant}' is neither 'baseline' nor 'slam'")
    return variant


@train_app.command("ae")
def train_ae_command(variant: VariantOption, seed: SeedOption, resume: ResumeOption = False,
                     models_root: ModelsOption = Path("models"), metrics_root: MetricsOption = Path("metrics"),
                     params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Train AE_lidar on `ae.dataset`'s training blocks, with or without the SLAM loss."""
    from diffslam.experiments.ae.pipeline import train_autoencoder

    _logging()
    out = train_autoencoder(load_params(params), _variant(variant), seed, models_root, metrics_root, resume)
    typer.echo(f"ae {variant} seed {seed}: model in {out}")


@train_app.command("dslr-pretrain")
def train_dslr_pretrain_command(dataset: Annotated[str, typer.Option(help="carla64, ard16 or kitti.")],
                                seed: SeedOption, resume: ResumeOption = False,
                                models_root: ModelsOption = Path("models"),
                                metrics_root: MetricsOption = Path("metrics"),
                                params: ParamsOption = DEFAULT_PARAMS) -> None:
    """DSLR stages 1 (autoencoder) and 2 (pair discriminator), shared by both variants of a seed."""
    from diffslam.experiments.dslr.pipeline import pretrain

    _logging()
    out = pretrain(load_params(params), dataset, seed, models_root, metrics_root, resume)
    typer.echo(f"dslr {dataset} pretrain seed {seed}: models in {out}")


@train_app.command("dslr")
def train_dslr_command(dataset: Annotated[str, typer.Option(help="carla64, ard16 or kitti.")],
                       variant: VariantOption, seed: SeedOption, resume: ResumeOption = False,
                       models_root: ModelsOption = Path("models"), metrics_root: MetricsOption = Path("metrics"),
                       params: ParamsOption = DEFAULT_PARAMS) -> None:
    """DSLR stage 3 (the adversarial dynamic encoder), with or without the SLAM loss."""
    from diffslam.experiments.dslr.pipeline import train_adversarial

    _logging()
    out = train_adversarial(load_params(params), dataset, _variant(variant), seed, models_root, metrics_root, resume)
    typer.echo(f"dslr {dataset} {variant} seed {seed}: model in {out}")


@evaluate_app.command("ae")
def evaluate_ae_command(models_root: ModelsOption = Path("models"), metrics_root: MetricsOption = Path("metrics"),
                        tables_root: TablesOption = Path("tables"), params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Chamfer distance of every AE_lidar run on runs 08-14: metrics/ae/chamfer.json, Tables 4 and A2."""
    from diffslam.experiments.ae.pipeline import chamfer_summary, evaluate_autoencoder, write_autoencoder_tables

    _logging()
    records = evaluate_autoencoder(load_params(params), models_root)
    write_json(metrics_root / "ae" / "chamfer.json", chamfer_summary(records))
    tables = write_autoencoder_tables(records, tables_root, metrics_root / "records")
    typer.echo(tables["table4"].to_string(index=False))


@evaluate_app.command("dslr")
def evaluate_dslr_command(models_root: ModelsOption = Path("models"), metrics_root: MetricsOption = Path("metrics"),
                          tables_root: TablesOption = Path("tables"), params: ParamsOption = DEFAULT_PARAMS) -> None:
    """Chamfer distance of every DSLR run on its test runs: metrics/dslr/chamfer.json, Tables 2 and A1."""
    from diffslam.experiments.dslr.evaluation import chamfer_json, evaluate_dslr_chamfer, write_dslr_chamfer_tables

    _logging()
    records = evaluate_dslr_chamfer(load_params(params), models_root)
    write_json(metrics_root / "dslr" / "chamfer.json", chamfer_json(records))
    tables = write_dslr_chamfer_tables(records, tables_root, metrics_root / "records")
    typer.echo(tables["table2"].to_string(index=False))


@evaluate_app.command("navigation")
def evaluate_navigation_command(models_root: ModelsOption = Path("models"),
                                metrics_root: MetricsOption = Path("metrics"),
                                tables_root: TablesOption = Path("tables"),
                                params: ParamsOption = DEFAULT_PARAMS) -> None:
    """KISS-ICP on DSLR's translations of each SLAM run (and on the raw dynamic and true static scans):
    trajectories under metrics/trajectories/, metrics/navigation/kiss_icp.json, Table 3."""
    from diffslam.experiments.dslr.navigation import navigate_dslr, write_navigation_table

    _logging()
    records, reports = navigate_dslr(load_params(params), models_root, metrics_root / "trajectories")
    write_json(metrics_root / "navigation" / "kiss_icp.json", reports)
    table = write_navigation_table(records, tables_root, metrics_root / "records")
    typer.echo(table.to_string(index=False))
