"""The experiments' command groups: `diffslam train|evaluate|table|figures <command>`, one sub-command per
command an experiment registers (`diffslam.experiments.common.registry`): each experiment of the catalogue
(`diffslam.experiments.catalogue.CATALOGUE`) that has an `experiment` module registers its commands when that
module is imported.

`train` runs `prepare_training` first, which re-executes the command under torchrun when
`runtime.nproc > 1`.
"""

from __future__ import annotations

import importlib
import importlib.util

import typer

from diffslam.cli.application import app
from diffslam.experiments.catalogue import CATALOGUE
from diffslam.experiments.common.registry import Experiment, registered
from diffslam.train.launch import prepare_training

GROUP_HELP = {
    "train": "Train a model (one variant, one seed); runtime.nproc > 1 runs it under torchrun.",
    "evaluate": "Evaluate trained models on their test split.",
    "table": "Aggregate evaluation results over seeds into a long-form table.",
    "figures": "Figure samples for the reports, from trained models (a pipeline stage).",
}
groups = {name: typer.Typer(help=text, no_args_is_help=True, callback=prepare_training if name == "train" else None)
          for name, text in GROUP_HELP.items()}
for name, group in groups.items():
    app.add_typer(group, name=name)
_attached: set[tuple[str, str]] = set()


def attach(experiment: Experiment) -> None:
    """Add the commands of a registered `experiment` to their groups (again attaching one is a no-op)."""
    for group, commands in experiment.commands.items():
        for command, function in commands.items():
            if (group, command) not in _attached:
                groups[group].command(command)(function)
                _attached.add((group, command))


def load_experiments() -> list[Experiment]:
    """Import the `experiment` module of every experiment of the catalogue that has one (registering its
    commands); the registered experiments."""
    for name in CATALOGUE:
        if importlib.util.find_spec(f"diffslam.experiments.{name}.experiment") is not None:
            importlib.import_module(f"diffslam.experiments.{name}.experiment")
    return registered()


for _experiment in load_experiments():
    attach(_experiment)
