"""The SLAM-branch check's command-line entry, registered as the `slam_branch` experiment:
`diffslam evaluate slam-branch` (the accuracy check: the branch's odometry on each baseline's outputs and targets).

The command loads `Params` and unpacks it here: the check receives the sections it reads (`ae`, `gndnet`,
`range_images`, `slam`) and `data.root`, never the whole `Params`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from diffslam.atomic import write_json
from diffslam.config import DEFAULT_PARAMS
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.catalogue import load_params
from diffslam.experiments.common.options import ParamsOption, log_to_stderr
from diffslam.experiments.common.registry import Experiment, register

FRAMES = 12
"""Scans per model by default (GndNet: SLAM scans, every `frame_step`-th); fewer when the sequence is shorter."""


GndNetRunOption = Annotated[Path | None, typer.Option(help="GndNet's baseline run folder (e.g. "
                                                    "models/gndnet/baseline/seed0); left out: not checked.")]
DslrRunOption = Annotated[Path | None, typer.Option(help="DSLR's stage-3 baseline run folder (e.g. "
                                                  "models/dslr/carla64/baseline/seed0); left out: not checked.")]
AeRunOption = Annotated[Path | None, typer.Option(help="AE_lidar's baseline run folder (e.g. "
                                                "models/ae/carla64/baseline/seed0); left out: not checked.")]
FramesOption = Annotated[int, typer.Option(help="First scans of the first test sequence (at least 2; GndNet: "
                                                "SLAM scans, every frame_step-th).")]


def check_runs(runs: dict[str, Path | None]) -> dict[str, Path]:
    """The given run folders ({model: folder}); a one-line error naming the option of a missing folder, or
    when none is given."""
    given = {model: Path(run) for model, run in runs.items() if run is not None}
    if not given:
        raise ParamsError("give at least one of --gndnet-run, --dslr-run, --ae-run")
    for model, run in given.items():
        if not run.is_dir():
            raise DataError(f"--{model}-run: {run}: no such run folder")
    return given


def evaluate(out: Annotated[Path, typer.Option(help="The check's JSON to write.")],
             gndnet_run: GndNetRunOption = None, dslr_run: DslrRunOption = None, ae_run: AeRunOption = None,
             frames: FramesOption = FRAMES,
             params: ParamsOption = DEFAULT_PARAMS) -> None:
    """The SLAM branch's odometry (each model's own ICP parameters) on the model's outputs and on its targets
    against the true motion: per-step length and heading errors, medians, trajectories."""
    from diffslam.experiments.slam_branch.check import check_frames, slam_branch_check, summary_line

    log_to_stderr()
    check_frames(frames)
    runs = check_runs({"gndnet": gndnet_run, "dslr": dslr_run, "ae": ae_run})
    p = load_params(params)
    result = slam_branch_check(p.ae, p.gndnet, p.range_images, p.slam, p.data.root, runs, frames)
    write_json(out, result)
    for model, entry in result["models"].items():
        typer.echo(summary_line(model, entry))
    typer.echo(f"slam-branch check in {out}")


EXPERIMENT = register(Experiment("slam_branch", {"evaluate": {"slam-branch": evaluate}}))
