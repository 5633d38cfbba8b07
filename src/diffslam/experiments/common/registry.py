"""The registry of experiments: what `diffslam train|evaluate|table|figures <experiment>` can run.

An experiment registers its command-line entry points (typer command functions, whose options are the
stage's inputs and outputs) under the command groups; the CLI adds one sub-command per registered name.
Registering is the one step that makes a new experiment package reachable from the command line (README,
"Adding a model").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from diffslam.errors import ParamsError

GROUPS = ("train", "evaluate", "table", "figures")
"""The command groups an experiment may fill: `diffslam <group> <command>`."""


@dataclass(frozen=True)
class Experiment:
    """One experiment: its name and, per group of `GROUPS`, sub-command name -> typer command function.

    name:     the experiment's name (its package and params section, e.g. 'gndnet').
    commands: e.g. {"train": {"gndnet": train_fn}, "evaluate": {"gndnet": evaluate_fn}}; an experiment with
              several training stages registers several train commands (DSLR: 'dslr-pretrain', 'dslr').
    """

    name: str
    commands: dict[str, dict[str, Callable]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = set(self.commands) - set(GROUPS)
        if unknown:
            raise ParamsError(f"experiment '{self.name}': unknown command groups {sorted(unknown)} "
                              f"(known: {', '.join(GROUPS)})")


_EXPERIMENTS: dict[str, Experiment] = {}


def register(experiment: Experiment) -> Experiment:
    """Add `experiment`; registering the same name twice is an error unless it is the same object."""
    known = _EXPERIMENTS.get(experiment.name)
    if known is not None and known is not experiment:
        raise ParamsError(f"experiment '{experiment.name}' is already registered")
    taken = {(group, command): other.name for other in _EXPERIMENTS.values() if other is not experiment
             for group, commands in other.commands.items() for command in commands}
    for group, commands in experiment.commands.items():
        for command in commands:
            if (group, command) in taken:
                raise ParamsError(f"experiment '{experiment.name}': `diffslam {group} {command}` is already "
                                  f"registered by '{taken[group, command]}'")
    _EXPERIMENTS[experiment.name] = experiment
    return experiment


def registered() -> list[Experiment]:
    """The registered experiments, in registration order."""
    return list(_EXPERIMENTS.values())


def get_experiment(name: str) -> Experiment:
    """The experiment called `name`; a `ParamsError` listing the registered ones otherwise."""
    if name not in _EXPERIMENTS:
        raise ParamsError(f"no experiment '{name}' (registered: {', '.join(_EXPERIMENTS) or 'none'})")
    return _EXPERIMENTS[name]
