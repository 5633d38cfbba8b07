"""gamma chosen on validation: a sweep over a grid, the chosen weight in `metrics/gamma/<model>.json`.

The authors' gamma = 1 does not carry over to this implementation (their L1 is summed over the image where
ours is averaged, and their ICP runs on metres / 120 where ours uses metres), and the measured scale gap is
two orders of magnitude. So each model's gamma is chosen, by one stage and for one seed on a short schedule,
on its validation block (never on test runs): `select_gamma` trains and validates once per grid value and
keeps the best validation metric. Ties, and metrics equal up to rounding, go to the smaller gamma (the one
closer to the baseline); a non-finite metric (a diverged run) is never chosen. A choice at the grid's edge is
not a choice: the best may lie beyond it. So when the grid's largest (or its smallest non-zero) gamma wins, one
more decade beyond that edge (x 10, or / 10) is tried before the stage commits, and the choice file says where
the winner lies (`edge`): `smallest` after the extension means the validation block prefers the SLAM loss as
weak as tried (off, in the limit). The training stages read the
choice with `resolve_gamma` when their params say `gamma: auto`; a number in the params overrides it.

`sweep_gamma` is the stages' short schedule: the model's warm-up (model loss only, identical for every gamma)
is trained once; from its weights each gamma then runs one SLAM epoch and one model-only epoch at the
learning rate the full schedule has at its first SLAM epoch (a fresh optimiser), and is scored on the
validation block. Both variants' training stages then use the one chosen value.
"""

from __future__ import annotations

import json
import logging
import math
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from torch import nn

from diffslam.atomic import write_json
from diffslam.config.training import TrainingParams
from diffslam.errors import DataError, ParamsError
from diffslam.train.seeding import seed_everything
from diffslam.train.trainer import TrainTask, fit
from diffslam.workers import forked_map

log = logging.getLogger(__name__)


def gamma_file(model: str, metrics_root: str | Path = "metrics") -> Path:
    """`metrics/gamma/<model>.json`, where the gamma-selection stage of `model` writes its choice."""
    return Path(metrics_root) / "gamma" / f"{model}.json"


@dataclass(frozen=True)
class GammaChoice:
    """A finished sweep: the grid, the validation metric per gamma (in grid order), the chosen gamma, the rule."""

    model: str
    grid: list[float]
    metric: list[float]
    metric_name: str
    higher_is_better: bool
    chosen: float
    rule: str
    extension: float | None = None
    edge: str = ""
    """`largest` or `smallest` when the chosen gamma is still at an edge of the grid with its extension (the
    decade tried beyond an edge choice), else empty."""


def select_gamma(grid: Sequence[float], train_and_validate: Callable[[float], float], *, model: str,
                 higher_is_better: bool = False, metric_name: str = "metric",
                 out_path: str | Path | None = None, workers: int = 1) -> GammaChoice:
    """Run `train_and_validate(gamma)` for every gamma of `grid` (its validation metric) and pick the best,
    `workers` gammas at once (`diffslam.workers.forked_map`: each from the caller's state).

    The rule: the best finite metric (lowest, or highest with `higher_is_better`); among equal metrics the
    smallest gamma; a winner at the grid's largest or smallest non-zero gamma has the decade beyond it tried
    too (`extension`), and the grid and metrics then hold it in order. Writes the choice as JSON to `out_path`
    when given ({model, grid, metric, metric_name, higher_is_better, chosen, rule, extension, edge}).
    `ParamsError` for an empty grid or one with repeated values; `DataError` when no gamma gives a finite metric."""
    values = [float(g) for g in grid]
    if not values or len(set(values)) != len(values) or any(g < 0 for g in values):
        raise ParamsError(f"gamma grid {values}: need distinct non-negative values")
    metrics = [float(m) for m in forked_map(train_and_validate, values, workers)]
    chosen = _best(values, metrics, higher_is_better, model)
    extension = _beyond_edge(values, chosen)
    if extension is not None:
        log.info("gamma selection for %s: %g is at the grid's edge; trying %g", model, chosen, extension)
        metrics.append(float(train_and_validate(extension)))
        values.append(extension)
        order = sorted(range(len(values)), key=values.__getitem__)
        values, metrics = [values[i] for i in order], [metrics[i] for i in order]
        chosen = _best(values, metrics, higher_is_better, model)
    for gamma, metric in zip(values, metrics, strict=True):
        log.info("gamma selection for %s: gamma %g -> validation %s %.6g", model, gamma, metric_name, metric)
    edge = ("largest" if chosen == max(values) else "smallest" if chosen == min(values) else "") \
        if len(values) > 1 else ""
    direction = "highest" if higher_is_better else "lowest"
    rule = (f"{direction} validation {metric_name} over the grid (one seed, the validation block); "
            f"ties to the smaller gamma; non-finite metrics excluded; a choice at the grid's largest or smallest "
            f"non-zero gamma tries one more decade beyond it")
    choice = GammaChoice(model, values, metrics, metric_name, higher_is_better, chosen, rule, extension, edge)
    if out_path is not None:
        write_json(out_path, asdict(choice))
    return choice


def _best(values: list[float], metrics: list[float], higher_is_better: bool, model: str) -> float:
    """The gamma of the best finite metric, ties to the smaller gamma; `DataError` when none is finite."""
    finite = [(m, g) for g, m in zip(values, metrics, strict=True) if math.isfinite(m)]
    if not finite:
        raise DataError(f"gamma selection for {model}: no gamma of {values} gave a finite validation metric")
    sign = -1.0 if higher_is_better else 1.0
    return min(finite, key=lambda mg: (sign * mg[0], mg[1]))[1]


def _beyond_edge(values: list[float], chosen: float) -> float | None:
    """The decade beyond the grid's edge that `chosen` sits on (x 10 above its largest, / 10 below its smallest
    non-zero value), or None when it is inside the grid, the only value, or gamma = 0."""
    if len(values) < 2 or chosen <= 0:
        return None
    if chosen == max(values):
        return chosen * 10.0
    if chosen == min(values):
        return chosen / 10.0
    return None


def read_chosen_gamma(path: str | Path) -> float:
    """The `chosen` gamma of a selection file; `DataError` naming the file if missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no gamma-selection file (run the model's gamma-selection stage first)")
    try:
        chosen = float(json.loads(path.read_text())["chosen"])
    except (ValueError, KeyError, TypeError) as err:
        raise DataError(f"{path}: not a gamma-selection file ({err})") from None
    if not math.isfinite(chosen) or chosen < 0:
        raise DataError(f"{path}: chosen gamma {chosen} is not a non-negative number")
    return chosen


def resolve_gamma(training: TrainingParams, path: str | Path) -> TrainingParams:
    """`training` with `gamma: auto` replaced by the chosen value in `path`; a numeric gamma is kept as is."""
    if not isinstance(training.gamma, str):
        return training
    return training.model_copy(update={"gamma": read_chosen_gamma(path)})


def selection_schedule(training: TrainingParams, gamma: float) -> TrainingParams:
    """The per-gamma schedule after the shared warm-up: one SLAM epoch, then one model-only epoch (`fit`
    without a validator drops the window epoch that falls on the final epoch), at the learning rate that
    StepLR gives the full schedule's first SLAM epoch (`warmup_epochs + slam_every`)."""
    opt = training.optimiser
    first_slam = training.warmup_epochs + training.slam_every
    lr = opt.lr * opt.lr_decay ** ((first_slam - 1) // opt.lr_step_epochs)
    return training.model_copy(update={"epochs": 2, "warmup_epochs": 0, "slam_every": 1, "gamma": float(gamma),
                                       "optimiser": opt.model_copy(update={"lr": lr})})


def sweep_gamma(build_task: Callable[[], TrainTask], training: TrainingParams, validate: Callable[[nn.Module], float],
                *, model: str, out_path: str | Path, higher_is_better: bool = False, metric_name: str = "metric",
                seed: int = 0, work_dir: str | Path | None = None, workers: int = 1) -> GammaChoice:
    """Choose `model`'s gamma over `training.gamma_grid` on a short schedule (module docstring) and write it
    to `out_path` (`select_gamma`).

    build_task: the training task on the training split, its model built after `seed_everything(seed)`.
    validate:   the validation block's metric of a model (it must leave the weights alone).
    work_dir:   where the temporary runs go (default: a temporary folder, removed afterwards).
    workers:    gammas trained at once, each from the warm state in a process of its own (the task's
                reference trajectories are computed before, once, where it has them to compute, so the
                metrics do not depend on `workers`)."""
    with tempfile.TemporaryDirectory(prefix=f"gamma_{model}_") as tmp:
        root = Path(work_dir) if work_dir is not None else Path(tmp)
        seed_everything(seed)
        task = build_task()
        if training.warmup_epochs > 0:
            warmup = training.model_copy(update={"epochs": training.warmup_epochs, "gamma": 0.0})
            fit(task, warmup, root / "warmup", seed=seed, use_slam=False, desc=f"{model} gamma warm-up")
        warm = {k: v.detach().clone() for k, v in task.model.state_dict().items()}
        if hasattr(task, "prepare_references"):  # once, for every gamma (and every worker) alike
            task.prepare_references()

        def train_and_validate(gamma: float) -> float:
            task.model.load_state_dict(warm)
            fit(task, selection_schedule(training, gamma), root / f"gamma_{gamma:g}", seed=seed, use_slam=True,
                desc=f"{model} gamma {gamma:g}")
            return float(validate(task.model))

        return select_gamma(training.gamma_grid, train_and_validate, model=model,
                            higher_is_better=higher_is_better, metric_name=metric_name, out_path=out_path,
                            workers=workers)
