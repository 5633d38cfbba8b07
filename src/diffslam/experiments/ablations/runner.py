"""Ablations of the SLAM loss: one factor at a time around the current parameters, trained and evaluated.

For the `ablations` section of params.yaml: the reference run is the `slam` variant of `ablations.model`
with `ablations.base` applied; each factor then sets its params key to each of its settings that differs
from the reference value, trains with every seed of `ablations.seeds`, and evaluates on the test split.
Results go to one long CSV (columns `factor, key, setting, is_default, seed, metric, value`), where the
reference run appears once per factor as that factor's default setting.

Unlike the experiments' pipeline functions, which receive their sections, these take the whole `Params`: a
factor's key may be any dotted params key, so the runner reads, overrides and re-validates the whole model,
and each run's `Runner` gets its own overridden `Params` and unpacks it into the model's sections, as a command
does.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.config.base import validate
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params
from diffslam.train.gamma import read_chosen_gamma
from diffslam.workers import forked_map, pinned_workers

log = logging.getLogger(__name__)

Runner = Callable[[Params, int, Path], dict[str, float]]
"""One ablation run: (its overridden `Params`, seed, run folder) -> test metrics; the run's entry point, so it
takes the whole `Params` and unpacks the model's sections."""
COLUMNS = ["factor", "key", "setting", "is_default", "seed", "metric", "value"]


def get_key(params: Params, key: str) -> Any:
    """The value at a dotted params key (e.g. `slam.icp.gate`); `ParamsError` naming the key when absent. The
    whole `Params`: a factor's key may name any section."""
    value: Any = params.model_dump()
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            raise ParamsError(f"ablations: '{key}' is not a params key (no '{part}')")
        value = value[part]
    return value


def with_overrides(params: Params, overrides: dict[str, Any]) -> Params:
    """A copy of `params` with dotted keys set to new values, validated (a bad key or value is a ParamsError).
    It builds a whole `Params`, so it takes one."""
    data = params.model_dump()
    for key, value in overrides.items():
        get_key(params, key)
        *parents, leaf = key.split(".")
        node = data
        for part in parents:
            node = node[part]
        node[leaf] = value
    return validate(Params, data, f"ablations overrides {overrides}")


def _gndnet_runner(params: Params, seed: int, out_dir: Path) -> dict[str, float]:
    """GndNet's `Runner`: train the SLAM variant with the run's `params` and evaluate it; the sections are
    unpacked here, as `diffslam train gndnet` does."""
    from diffslam.experiments.gndnet.pipeline import evaluate_gndnet, train_gndnet

    train_gndnet(params.gndnet, params.slam, params.runtime, params.data.root, "slam", seed, out_dir,
                 curves_path=out_dir / "curves.csv")
    return evaluate_gndnet(params.gndnet, params.runtime, params.data.root, out_dir)["metrics"]


RUNNERS: dict[str, Runner] = {"gndnet": _gndnet_runner}


def plan(params: Params, gamma_path: str | Path | None = None
         ) -> tuple[Params, list[tuple[str, str, Any, bool, dict[str, Any]]]]:
    """The reference params and the runs: (factor, key, setting, is_default, overrides) per factor setting.
    With `gamma_path` (the model's gamma-selection file), the reference's `gamma: auto` becomes the chosen
    value, so the gamma factor's default row is the chosen gamma beside the factor's own values. It builds the
    reference and each run's overrides of the whole `Params`, so it takes one."""
    reference = with_overrides(params, params.ablations.base)
    key = f"{params.ablations.model}.training.gamma"
    if gamma_path is not None and get_key(reference, key) == "auto":
        reference = with_overrides(reference, {key: read_chosen_gamma(gamma_path)})
    runs = []
    for factor, spec in params.ablations.factors.items():
        current = get_key(reference, spec.key)
        runs.append((factor, spec.key, current, True, {}))
        runs += [(factor, spec.key, v, False, {spec.key: v}) for v in dict.fromkeys(spec.values) if v != current]
    return reference, runs


def run_ablations(params: Params, out_csv: str | Path, models_dir: str | Path,
                  runner: Runner | None = None, gamma_path: str | Path | None = None) -> pd.DataFrame:
    """Train and evaluate every planned setting for every seed (the distinct runs side by side, each in a
    process of its own under the CPU pin: `diffslam.workers`); write and return the long results table.
    `gamma_path`: the model's gamma-selection file, for a reference with `gamma: auto` (see `plan`). It takes
    the whole `Params`: it builds every run's overridden `Params` (`plan`, `with_overrides`) for the runner."""
    runner = runner or RUNNERS[params.ablations.model]
    reference, runs = plan(params, gamma_path)
    jobs = [(run, seed) for run in runs for seed in params.ablations.seeds]
    distinct: dict[tuple, tuple[Params, int, Path]] = {}
    for (factor, _key, setting, _, overrides), seed in jobs:
        ident = (tuple(sorted(overrides.items())), seed)
        if ident not in distinct:
            name = "reference" if not overrides else f"{factor}_{setting}"
            distinct[ident] = (with_overrides(reference, overrides), seed, Path(models_dir) / name / f"seed{seed}")

    def train_and_evaluate(ident: tuple) -> dict[str, float]:
        run_params, seed, out_dir = distinct[ident]
        log.info("ablation %s seed %d -> %s", dict(ident[0]) or "reference", seed, out_dir)
        return runner(run_params, seed, out_dir)

    idents = list(distinct)
    workers = pinned_workers(params.runtime, len(idents))
    results_of = dict(zip(idents, forked_map(train_and_evaluate, idents, workers, desc="ablations"), strict=True))
    rows = []
    for (factor, key, setting, is_default, overrides), seed in jobs:
        metrics = results_of[(tuple(sorted(overrides.items())), seed)]
        rows += [(factor, key, str(setting), is_default, seed, metric, float(value))
                 for metric, value in metrics.items()]
    results = pd.DataFrame(rows, columns=COLUMNS)
    atomic_write(out_csv, lambda tmp: results.to_csv(tmp, index=False, float_format="%.8g"))
    log.info("ablations: %d runs, results in %s", len(idents), out_csv)
    return results
