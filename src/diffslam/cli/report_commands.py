"""Commands for parameters, profiles and reports."""

from pathlib import Path
from typing import Annotated

import typer

from diffslam.cli.app import app
from diffslam.config import DEFAULT_PARAMS, load_params


@app.command("check-params")
def check_params(path: Annotated[Path, typer.Argument(help="Parameter file to validate.")] = DEFAULT_PARAMS) -> None:
    """Validate a parameter file: prints 'ok' or one line per unknown or wrong key."""
    load_params(path)
    typer.echo(f"{path}: ok")
