"""Commands for building and inspecting the benchmark: `diffslam prepare`, `diffslam dataset-stats`."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from diffslam.atomic import write_json
from diffslam.cli.application import app
from diffslam.config import DEFAULT_PARAMS
from diffslam.config.data import SET_NAMES
from diffslam.data.benchmark import open_set
from diffslam.data.stats import set_figures, summarise, test_frame_figures
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import load_params
from diffslam.inputs import refuse_inputs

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
               f" {'returns/frame':>13} {'dyn px':>7} {'co-mov':>7}")
    for name, f in figures.items():
        s = f["summary"]
        typer.echo(f"{name:8} {s['sequences']:4d} {s['frames']:6d} {s['ground_share']:7.3f} {s['static_share']:7.3f}"
                   f" {s['dynamic_share']:7.3f} {s['hidden_static_share_mean']:7.3f} {s['returns_per_frame']:13.0f}"
                   f" {s.get('dynamic_pixel_share', float('nan')):7.3f} {s.get('co_moving_share', float('nan')):7.3f}")
    typer.echo("shares of returns per label; hidden: share of the static scene's returns that actors occlude;\n"
               "dyn px: median share of the models' input pixels that are dynamic (test frames); co-mov: share of\n"
               "those on actors moving at under 2 m/s relative to the ego")


def _figures(root: str, sets: tuple[str, ...], crops: dict) -> dict[str, dict]:
    """Each set's figures; the summary's input-pixel figures are over its test frames (`test_frame_figures`),
    through the range-image models' crop of the set (`range_images.preprocess.crop`)."""
    out = {}
    for name in sets:
        bset = open_set(root, name)
        per_seq = set_figures(bset, crops.get(name))
        summary = summarise(per_seq) | (test_frame_figures(bset, crops[name]) if name in crops else {})
        out[name] = {"summary": summary, "sequences": per_seq}
    return out


@app.command("prepare")
def prepare_command(
    params: ParamsOpt = DEFAULT_PARAMS,
    sets: SetsOpt = None,
    stats_out: Annotated[Path, typer.Option(help="where to write the realism figures")] = Path("metrics/dataset.json"),
) -> None:
    """Build the benchmark of params `data` (simulated, or imported from real data) under `data.root`."""
    from diffslam.data.prepare import prepare, root_lock
    from diffslam.workers import pinned_workers

    logging.basicConfig(level=logging.INFO, format="%(message)s")
    loaded = load_params(params)
    data, crops = loaded.data, loaded.range_images.preprocess.crop
    chosen = _check_sets(sets)
    refuse_inputs({"--stats-out": stats_out}, [params])
    with root_lock(data):  # a second prepare of this root waits, the figures included
        prepare(data, chosen, pinned_workers(loaded.runtime))
        # the figures cover every complete set under the root, so rebuilding one set keeps the others' figures
        present = tuple(n for n in SET_NAMES if n in chosen or (Path(data.root) / n / "meta.json").is_file())
        figures = _figures(data.root, present, crops)
        write_json(stats_out, figures)
    _print_summary(figures)
    typer.echo(f"wrote {stats_out}")


@app.command("dataset-stats")
def dataset_stats_command(
    params: ParamsOpt = DEFAULT_PARAMS,
    sets: SetsOpt = None,
) -> None:
    """Print the realism figures of the prepared benchmark (label shares, occlusion by actors)."""
    loaded = load_params(params)
    _print_summary(_figures(loaded.data.root, _check_sets(sets), loaded.range_images.preprocess.crop))
