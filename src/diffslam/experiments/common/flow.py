"""The experiment flow every model trains through: a training run of one variant and seed, and gamma selection.

A model provides a `ModelSteps`: its name (its params section and its gamma file `metrics/gamma/<name>.json`),
its `TrainingParams`, `build_task(device) -> (task, meta)` (the task's model built from the current torch seed),
the validation metric of the gamma sweep and its name, a run label for the logs, and optionally a step after
`fit` (DSLR saves its whole translator). The flow does the rest, once for every model:

    train_run:    check the variant; for the SLAM variant resolve `gamma: auto` from the gamma file; seed; build
                  the task on the runtime's device; for the SLAM variant prepare the reference trajectories in
                  `<out>/<references file>`; `fit` with the model's meta plus variant and gamma; the after-fit step.
    select_gamma: `diffslam.train.gamma.sweep_gamma` over the grid, the task built in the sweep (after its seed)
                  and the validation metric built on its first use, from the built task and meta.

The order of these steps is the order of the RNG draws (`seed_everything` before `build_task`), so it is part
of the results: every model's runs draw the same numbers whichever model runs them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from diffslam.config.runtime import RuntimeParams
from diffslam.config.training import TrainingParams
from diffslam.errors import ParamsError
from diffslam.experiments.common.paths import check_variant
from diffslam.train import FitResult, TrainTask, fit, gamma_file, resolve_device, resolve_gamma, seed_everything
from diffslam.train.gamma import GammaChoice, sweep_gamma
from diffslam.workers import pinned_workers

Metric = Callable[[nn.Module], float]


@dataclass(frozen=True)
class ModelSteps:
    """What is a model's own in its training and gamma-selection stages (module docstring).

    name:         the params section and gamma file (`metrics/gamma/<name>.json`), the sweep's label.
    label:        the runs' label in logs and progress bars, e.g. "gndnet" or "dslr carla64".
    training:     the section's training params (`gamma` a number or "auto").
    build_task:   `build_task(device) -> (task, meta)`: the training task on `device`, its model built from the
                  current torch seed, and the metadata stored with the final model; the flow sets its "variant"
                  and "gamma" keys (a key already there keeps its place in the dict).
    references:   the file name of the reference-trajectory cache in the run folder (SLAM variant).
    validation:   `validation(task, meta, device) -> metric`: the gamma sweep's validation metric of a model (it
                  leaves the weights alone), built once, on the sweep's first validation; None where the steps
                  only train (`select_gamma` then refuses them).
    metric_name:  the metric's name in the gamma file (lower is better).
    after_fit:    `after_fit(task, meta, out, variant, seed)`, run after `fit` with `build_task`'s meta, or None.
    """

    name: str
    label: str
    training: TrainingParams
    build_task: Callable[[torch.device], tuple[Any, dict]]
    references: str
    validation: Callable[[Any, dict, torch.device], Metric] | None = None
    metric_name: str = "metric"
    after_fit: Callable[[Any, dict, Path, str, int], None] | None = None


def train_run(steps: ModelSteps, runtime: RuntimeParams, variant: str, seed: int, out: str | Path, *,
              curves_path: str | Path | None = None, timings_path: str | Path | None = None, resume: bool = False,
              gamma_path: str | Path | None = None) -> FitResult:
    """Train `steps`' model, `variant` ("baseline" or "slam") with `seed`, into the run folder `out` on the device
    of `runtime`; curves to `curves_path` (None: `<out>/curves.csv`), wall times to `timings_path`. The SLAM
    variant reads `gamma: auto` from `gamma_path` (None: `metrics/gamma/<name>.json`); the baseline needs no
    gamma file."""
    slam = check_variant(variant) == "slam"
    training = steps.training
    if slam:
        training = resolve_gamma(training, gamma_file(steps.name) if gamma_path is None else gamma_path)
    seed_everything(seed)
    task, meta = steps.build_task(resolve_device(runtime))
    out = Path(out)
    if slam:
        task.prepare_references(out / steps.references)
    result = fit(task, training, out, seed=seed, use_slam=slam, resume=resume, curves_path=curves_path,
                 timings_path=timings_path, meta={**meta, "variant": variant, "gamma": training.gamma},
                 desc=f"{steps.label} {variant} seed{seed}")
    if steps.after_fit is not None:
        steps.after_fit(task, meta, out, variant, seed)
    return result


def select_gamma(steps: ModelSteps, runtime: RuntimeParams, out_json: str | Path) -> GammaChoice:
    """The gamma-selection stage: `steps.training.gamma_grid` on the short schedule of
    `diffslam.train.gamma.sweep_gamma` (seed 0), scored by `steps`' validation metric; writes `out_json`."""
    if steps.validation is None:
        raise ParamsError(f"{steps.name}: these steps have no validation metric to choose gamma by")
    validation = steps.validation
    device = resolve_device(runtime)
    built: dict = {}

    def build() -> TrainTask:
        built["task"], built["meta"] = steps.build_task(device)
        return built["task"]

    def validate(model: nn.Module) -> float:
        if "metric" not in built:
            built["metric"] = validation(built["task"], built["meta"], device)
        return built["metric"](model)

    return sweep_gamma(build, steps.training, validate, model=steps.name, out_path=out_json,
                       metric_name=steps.metric_name, workers=pinned_workers(runtime, len(steps.training.gamma_grid)))
