"""The `diffslam` command line. Each concern's commands live in their own module under `diffslam.cli`.

`main` runs the app and turns the package's input errors (`DiffslamError`) into a one-line message on
stderr and exit status 2, so that a bad file or parameter never shows a traceback.
"""

import sys

from diffslam.cli import (  # noqa: F401  (each module registers its commands)
    data_commands,
    experiment_commands,
    report_commands,
    slam_commands,
)
from diffslam.cli.app import app
from diffslam.errors import DiffslamError


def main() -> None:
    """Console entry point."""
    try:
        app()
    except DiffslamError as err:
        print(f"diffslam: error: {err}", file=sys.stderr)
        sys.exit(2)


__all__ = ["app", "main"]
