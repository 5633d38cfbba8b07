"""The `diffslam` typer application that every command module adds its commands to."""

import typer

app = typer.Typer(
    name="diffslam",
    help="Differentiable LiDAR SLAM as a training loss: data, odometry, training, evaluation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root() -> None:
    """Differentiable LiDAR SLAM as a training loss: data, odometry, training, evaluation."""
