"""`diffslam jobs`: several `diffslam` commands at once, sharing the machine's cores (a pipeline stage that
trains the two variants of a seed, or every seed of a dataset, in one go; `diffslam.train.jobs`).

`--for NAME=KEY` repeats each command that holds `{NAME}` once for every value of the list at params key
KEY (e.g. `--for seed=dslr.seeds`): DVC cannot put a list into a stage's command, so the stage names the
key and this command reads it."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer

from diffslam.cli.application import app
from diffslam.config.base import DEFAULT_PARAMS, read_yaml
from diffslam.errors import ParamsError
from diffslam.train.jobs import plan_jobs, run_jobs
from diffslam.train.launch import load_runtime


def parse_command(line: str, position: int) -> list[str]:
    """The words of one quoted command line (`diffslam` itself left out), or a one-line `ParamsError`."""
    try:
        words = shlex.split(line)
    except ValueError as err:
        raise ParamsError(f"jobs: command {position} ({line!r}): {err}") from None
    if words[:1] == ["diffslam"]:
        words = words[1:]
    if not words or words[0].startswith("-"):
        raise ParamsError(f"jobs: command {position} ({line!r}) names no diffslam command")
    return words


def params_list(values: dict, key: str, source: Path) -> list:
    """The list at dotted `key` of a params mapping, or a one-line `ParamsError` naming the file and key."""
    value = values
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            raise ParamsError(f"jobs: --for: {source} has no key '{key}'")
        value = value[part]
    if not isinstance(value, list) or not value:
        raise ParamsError(f"jobs: --for: {source}: '{key}' is not a non-empty list (got {value!r})")
    return value


def expand(lines: list[str], loops: list[str], values: dict, source: Path) -> list[str]:
    """`lines` with each `{NAME}` line repeated for every value of its `NAME=KEY` loop (in order)."""
    for loop in loops:
        name, sep, key = loop.partition("=")
        if not sep or not name.isidentifier() or not key:
            raise ParamsError(f"jobs: --for {loop!r}: expected NAME=KEY, e.g. seed=dslr.seeds")
        items = params_list(values, key, source)
        lines = [line.replace(f"{{{name}}}", str(item)) for line in lines
                 for item in (items if f"{{{name}}}" in line else [None])]
    return lines


@app.command("jobs")
def jobs(commands: Annotated[list[str], typer.Argument(help="diffslam command lines, each one quoted, e.g. "
                                                           "'train ae --variant slam --seed 0 ...'.")],
         loops: Annotated[list[str] | None, typer.Option("--for", help="NAME=KEY: repeat each command holding "
                                                         "{NAME} for every value of params list KEY.")] = None,
         logs: Annotated[Path, typer.Option(help="Folder of the commands' log files.")] = Path("logs/jobs"),
         params: Annotated[Path, typer.Option(help="Parameter file: its `runtime` section plans the run, its "
                                                   "lists feed --for.")] = DEFAULT_PARAMS) -> None:
    """Run the diffslam COMMANDS at once (runtime.jobs: auto shares the CPU cores between them; one after
    the other on CUDA); fails, after all have ended, if any of them failed."""
    lines = expand(commands, loops or [], read_yaml(params) if loops else {}, params)
    words = [parse_command(line, i + 1) for i, line in enumerate(lines)]
    plan = plan_jobs(load_runtime(params), len(words))
    run_jobs([[sys.executable, "-m", "diffslam", *w] for w in words], plan, logs,
             titles=[f"diffslam {shlex.join(w)}" for w in words])
    typer.echo(f"jobs: {len(words)} command(s) done")
