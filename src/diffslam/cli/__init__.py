"""The `diffslam` command line. Each concern's commands live in their own module under `diffslam.cli`.

`main` imports only the command module of the command it runs: the others import torch, the models and
pandas, seconds that were most of the start-up of a light pipeline stage such as `diffslam headline`.
`app`, the application with every module's commands, imports them all when named (`from diffslam.cli
import app`, as the tests do).

`main` first runs the command with the code of the checkout it runs in (`diffslam.cli.checkout`: a queued DVC
experiment's copy of the repository, not the workspace the package was installed from), then puts the process
under the CPU pin of `params.yaml`'s `runtime` section (`diffslam.cpu_pin`: one instruction-set level and thread
count for numpy, torch, oneDNN, MKL and OpenBLAS), before any command module imports them; the processes a
command starts inherit it. `main` also turns the package's input errors (`DiffslamError`) into a one-line message
on stderr and exit status 2, so that a bad file or parameter never shows a traceback.
"""

from __future__ import annotations

import importlib
import sys

import typer

from diffslam import cpu_pin, inputs
from diffslam.cli import application, checkout
from diffslam.errors import DiffslamError

COMMANDS = {
    "data_commands": ("prepare", "dataset-stats"),
    "experiment_commands": ("train", "evaluate", "table", "figures"),
    "report_commands": ("check-params", "params", "profile", "ablate", "report", "readme-results", "headline",
                        "trajectory-plots"),
    "slam_commands": ("register", "odometry", "traj-metrics", "chamfer"),
    "job_commands": ("jobs",),
    "verify_commands": ("verify",),
}
"""Command module -> the top-level commands and command groups it registers. A command none of them names
(`--help`, a typo) loads every module, in this order, that of `diffslam --help`."""


def load_commands(command: str | None = None) -> typer.Typer:
    """The application with the module of top-level `command` imported (so its commands registered); with
    every module when `command` is None or no known command (help, typer's error naming the choices)."""
    modules = [module for module, names in COMMANDS.items() if command in names] or list(COMMANDS)
    for module in modules:
        importlib.import_module(f"diffslam.cli.{module}")
    return application.app


def __getattr__(name: str) -> typer.Typer:
    """`app`: the whole application, every command module loaded (module attributes looked up lazily, PEP 562)."""
    if name == "app":
        return load_commands()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    """Console entry point: `sys.argv`'s first word, when not an option, picks the command module to load."""
    first = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else None
    checkout.reexec_in_checkout()  # a queued experiment's copy of the repository runs its own code
    inputs.reset()  # the files an earlier command of this process read (the tests run many)
    try:
        cpu_pin.apply(sys.argv[1:])
        app = load_commands(first)
        app()
    except DiffslamError as err:
        print(f"diffslam: error: {err}", file=sys.stderr)
        sys.exit(2)


__all__ = ["COMMANDS", "app", "load_commands", "main"]
