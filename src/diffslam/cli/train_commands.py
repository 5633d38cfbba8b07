"""Commands for training and evaluating the models, and writing GndNet's Table 1.

`diffslam train <model>` and `diffslam evaluate <model>` are command groups: `train_app` and
`evaluate_app` here; other models add their sub-commands with `@train_app.command("<model>")`.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from diffslam.cli.app import app
from diffslam.config import DEFAULT_PARAMS, load_params
from diffslam.train.launch import prepare_training

train_app = typer.Typer(help="Train a model (one variant, one seed); runtime.nproc > 1 runs it under torchrun.",
                        no_args_is_help=True, callback=prepare_training)
evaluate_app = typer.Typer(help="Evaluate a trained model on its test split.", no_args_is_help=True)
app.add_typer(train_app, name="train")
app.add_typer(evaluate_app, name="evaluate")

ParamsOption = Annotated[Path, typer.Option("--params", help="Parameter file.")]


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")


@train_app.command("gndnet")
def train_gndnet_command(
    variant: Annotated[str, typer.Option(help="baseline (L_model only) or slam (L_model + gamma * L_slam).")],
    seed: Annotated[int, typer.Option(help="Run seed (initial weights, shuffling).")],
    out: Annotated[Path, typer.Option(help="Run folder: checkpoint.pt after every epoch, model.pt at the end.")],
    curves: Annotated[Path | None, typer.Option(help="Per-epoch curves CSV (default OUT/curves.csv).")] = None,
    resume: Annotated[bool, typer.Option(help="Continue after the last checkpoint in OUT.")] = False,
    params: ParamsOption = DEFAULT_PARAMS,
) -> None:
    """Train GndNet on the train split of `gndnet.dataset`, with or without the SLAM loss."""
    from diffslam.experiments.gndnet.pipeline import train_gndnet

    _logging()
    result = train_gndnet(load_params(params), variant, seed, out, curves_path=curves, resume=resume)
    last = result.curves.iloc[-1]
    typer.echo(f"gndnet {variant} seed {seed}: {len(result.curves)} epochs, last loss_total "
               f"{last['loss_total']:.4g}; model in {out}")


@evaluate_app.command("gndnet")
def evaluate_gndnet_command(
    run: Annotated[Path, typer.Option(help="Run folder holding model.pt.")],
    out: Annotated[Path, typer.Option(help="Metrics JSON to write.")],
    params: ParamsOption = DEFAULT_PARAMS,
) -> None:
    """GndNet's protocol (MSE, mIoU, precision, recall, frames) on the test split of `gndnet.dataset`."""
    from diffslam.experiments.gndnet.pipeline import evaluate_gndnet

    _logging()
    metrics = evaluate_gndnet(load_params(params), run, out)["metrics"]
    typer.echo(" ".join(f"{k}={v:.4g}" for k, v in metrics.items()))


@app.command("gndnet-gradient")
def gndnet_gradient_command(
    out: Annotated[Path, typer.Option(help="JSON to write.")] = Path("metrics/gndnet/slam_gradient.json"),
    windows: Annotated[int, typer.Option(help="Training windows to measure.")] = 4,
    params: ParamsOption = DEFAULT_PARAMS,
) -> None:
    """|dL_slam/d elevation| with soft and with hard (the paper's) non-ground selection."""
    from diffslam.experiments.gndnet.pipeline import slam_gradient_check

    _logging()
    result = slam_gradient_check(load_params(params), windows, out)
    for mode, value in result["selection"].items():
        typer.echo(f"{mode}: mean |dL_slam/dh| = {value['grad_norm_mean']:.4g}")


@app.command("table1")
def table1_command(
    metrics_dir: Annotated[Path, typer.Option(help="Folder of the runs' <variant>_seed<k>.json.")] = Path(
        "metrics/gndnet"),
    out: Annotated[Path, typer.Option(help="Long-form table CSV.")] = Path("tables/table1_gndnet.csv"),
    records: Annotated[Path, typer.Option(help="Per-seed records CSV.")] = Path("metrics/records/table1_gndnet.csv"),
    params: ParamsOption = DEFAULT_PARAMS,
) -> None:
    """Table 1 (GndNet with and without the SLAM loss) over the seeds `gndnet.seeds`, in the long form."""
    from diffslam.experiments.gndnet.pipeline import VARIANTS, write_table1

    seeds = load_params(params).gndnet.seeds
    files = [metrics_dir / f"{variant}_seed{seed}.json" for variant in VARIANTS for seed in seeds]
    table = write_table1(files, out, records)
    typer.echo(table.to_string(index=False))
