"""The one home of run names: the two variants every experiment trains and the folder layout of their runs.

Stages pass every path on the command line (dvc.yaml spells them once); these helpers give the layout the
pipeline uses, for the evaluation commands that visit every run of a models folder and for tests:

    <models>/<experiment>[/<dataset>]/<variant>/seed<k>/      a run folder (model.pt, checkpoint.pt, meta)
    <metrics>/curves/<experiment>[/<dataset>]/<variant>/seed<k>.csv   its per-epoch curves
"""

from __future__ import annotations

from pathlib import Path

from diffslam.errors import ParamsError

VARIANTS = ("baseline", "slam")
"""baseline: L_model only; slam: L_model + gamma * L_slam on the schedule's epochs."""


def check_variant(variant: str) -> str:
    """`variant` if it is one of `VARIANTS`; a `ParamsError` naming the option otherwise."""
    if variant not in VARIANTS:
        raise ParamsError(f"--variant: '{variant}' is neither 'baseline' nor 'slam'")
    return variant


def run_dir(runs_root: str | Path, variant: str, seed: int) -> Path:
    """`<runs_root>/<variant>/seed<k>/`, where `runs_root` is an experiment's (and dataset's) models folder,
    e.g. `models/ae/carla64`."""
    return Path(runs_root) / variant / f"seed{seed}"


def curves_file(curves_root: str | Path, variant: str, seed: int) -> Path:
    """`<curves_root>/<variant>/seed<k>.csv`, e.g. under `metrics/curves/ae/carla64`."""
    return Path(curves_root) / variant / f"seed{seed}.csv"
