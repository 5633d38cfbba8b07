"""Command-line options every experiment's commands share (typer annotations), and their logging set-up."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

ParamsOption = Annotated[Path, typer.Option("--params", help="Parameter file.")]
VariantOption = Annotated[str, typer.Option(help="baseline (L_model only) or slam (L_model + gamma * L_slam).")]
SeedOption = Annotated[int, typer.Option(help="Run seed (initial weights, shuffling).")]
RunOutOption = Annotated[Path, typer.Option("--out", help="Run folder: checkpoint.pt after every epoch, model.pt "
                                            "at the end.")]
CurvesOption = Annotated[Path, typer.Option(help="Per-epoch curves CSV.")]
TimingsOption = Annotated[Path | None, typer.Option(help="Per-epoch wall-time CSV (epoch, seconds), kept out of the "
                                                  "curves so that they hold results only; none without it.")]
ResumeOption = Annotated[bool, typer.Option(help="Continue after the last checkpoint in the run folder.")]
GammaFileOption = Annotated[Path, typer.Option(
    "--gamma", help="The gamma-selection stage's JSON (metrics/gamma/<model>.json): the SLAM variant's gamma "
                    "when the params say `gamma: auto`.")]
GammaOutOption = Annotated[Path, typer.Option("--out", help="The gamma-selection JSON to write (grid, metric, "
                                                             "chosen).")]
RunOption = Annotated[Path, typer.Option(help="Run folder of a trained model.")]
SamplesOutOption = Annotated[Path, typer.Option("--out", help="The .npz file to write.")]
FramesOption = Annotated[int, typer.Option(help="Test frames to sample.")]
TablesOption = Annotated[Path, typer.Option(help="Folder of the table CSVs.")]
RecordsOption = Annotated[Path, typer.Option(help="Folder of the tables' per-seed records CSVs.")]
ReferencesOption = Annotated[Path | None, typer.Option(help="Records CSV of the reference predictors (the "
                                                       "`evaluate <experiment>-references` stage), added to "
                                                       "the tables as rows with n_seeds 1.")]
ReferencesOutOption = Annotated[Path, typer.Option("--out", help="Records CSV of the reference predictors.")]


def log_to_stderr() -> None:
    """INFO-level logging of the package's progress messages (training epochs, files written)."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
