"""Commands for building and inspecting the benchmark: `diffslam prepare`, `diffslam dataset-stats`."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from diffslam.atomic import write_json
from diffslam.cli.application import app
from diffslam.config import DEFAULT_PARAMS, load_params
from diffslam.config.data import SET_NAMES
from diffslam.data.benchmark import open_set
from diffslam.data.stats import set_figures, summarise
from diffslam.errors import ParamsError

ParamsOpt = Annotated[Path, typer.Option("--params", "-p", help="parameter file")]
SetsOpt = Annotated[list[str] | None, typer.Option("--set", "-s", help="only this set (repeatable)")]


def _check_sets(sets: list[str] | None) -> tuple[str, ...]:
    chosen = tuple(sets or SET_NAMES)
    unknown = [s for s in chosen if s not in SET_NAMES]
    if unknown:
        raise ParamsError(f"--set: unknown set(s) {unknown}; known: {list(SET_NAMES)}")
    return chosen


def _print_summary(figures: dict[str, dict]) -> None:
    typer.echo(f"{'set':8} {'seqs':>4} {'frames':>6} {'ground':>7} {'static':>7} {'dynamic':>7} {'hidden':>7}"
               f" {'returns/frame':>13}")
    for name, f in figures.items():
        s = f["summary"]
        typer.echo(f"{name:8} {s['sequences']:4d} {s['frames']:6d} {s['ground_share']:7.3f} {s['static_share']:7.3f}"
                   f" {s['dynamic_share']:7.3f} {s['hidden_static_share_mean']:7.3f} {s['returns_per_frame']:13.0f}")
    typer.echo("shares of returns per label; hidden: share of the static scene's returns that actors occlude")


def _figures(root: str, sets: tuple[str, ...]) -> dict[str, dict]:
    out = {}
    for name in sets:
        per_seq = set_figures(open_set(root, name))
        out[name] = {"summary": summarise(per_seq), "sequences": per_seq}
    return out


@app.command("prepare")
def prepare_command(
    params: ParamsOpt = DEFAULT_PARAMS,
    sets: SetsOpt = None,
    stats_out: Annotated[Path, typer.Option(help="where to write the realism figures")] = Path("metrics/dataset.json"),
) -> None:
    """Build the benchmark of params `data` (simulated, or imported from real data) under `data.root`."""
    from diffslam.data.prepare import prepare, root_lock

    logging.basicConfig(level=logging.INFO, format="%(message)s")
    data = load_params(params).data
    chosen = _check_sets(sets)
    with root_lock(data):  # a second prepare of this root waits, the figures included
        prepare(data, chosen)
        # the figures cover every complete set under the root, so rebuilding one set keeps the others' figures
        present = tuple(n for n in SET_NAMES if n in chosen or (Path(data.root) / n / "meta.json").is_file())
        figures = _figures(data.root, present)
        write_json(stats_out, figures)
    _print_summary(figures)
    typer.echo(f"wrote {stats_out}")


@app.command("dataset-stats")
def dataset_stats_command(
    params: ParamsOpt = DEFAULT_PARAMS,
    sets: SetsOpt = None,
) -> None:
    """Print the realism figures of the prepared benchmark (label shares, occlusion by actors)."""
    data = load_params(params).data
    _print_summary(_figures(data.root, _check_sets(sets)))
