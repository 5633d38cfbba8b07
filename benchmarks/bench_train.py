"""Time of a baseline epoch and of a SLAM epoch of a model's training, measured in one run, and their ratio.

    python benchmarks/bench_train.py gndnet [--params params.yaml] [--epochs-each 3] [--cache DIR] [--init RUN]
        [--set KEY=VALUE ...]

Each model registers a builder `params, device -> (task, TrainingParams)` in `BUILDERS`; the benchmark
builds the task's reference trajectories (odometry on the targets) as the SLAM training stage does before
its first epoch, written to / read from `DIR/<model>_references.npz` (default: a temporary folder, so built
afresh), and prints the seconds that took; then it trains the same task for `--epochs-each` baseline
epochs, then as many SLAM epochs (L_model + gamma * L_slam, the first SLAM epoch included), and prints the
mean seconds of each and the ratio SLAM / baseline (targets, with the stage-built cache free: at most 1.5 for
AE_lidar and DSLR, 2.5 for GndNet), in wall time and in this process's CPU time.
`--set gndnet.slam.association=nearest` (any dotted params key, YAML value) times a variant in the same way,
e.g. a SLAM branch on Open3D (`solver: compiled` with nearest-neighbour association) instead of its projective search.
`--init RUN` starts from a trained run's final weights (e.g. models/ae/carla64/baseline/seed0) instead of
fresh ones, so that the SLAM epochs register outputs like those of the training's own SLAM epochs, which
come after the warm-up: an untrained model's outputs are unlike them (DSLR's frozen, untrained decoder gives
scans with almost no ICP correspondences, so its fresh-weight SLAM epoch times an ICP with nothing to pair).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import torch
import yaml

from diffslam.config import DEFAULT_PARAMS
from diffslam.config.training import TrainingParams
from diffslam.errors import DataError, DiffslamError
from diffslam.experiments.ablations.runner import with_overrides
from diffslam.experiments.catalogue import Params, load_params
from diffslam.train import TrainTask, build_optimiser, load_model_state, resolve_device, seed_everything, train_epoch


def _gndnet(params: Params, device: torch.device) -> tuple[TrainTask, TrainingParams]:
    from diffslam.experiments.gndnet.pipeline import build_task

    return build_task(params.gndnet, params.slam, params.data.root, device)[0], params.gndnet.training


def _ae(params: Params, device: torch.device) -> tuple[TrainTask, TrainingParams]:
    from diffslam.experiments.ae.pipeline import build_task

    return build_task(params.ae, params.range_images, params.slam, params.data.root, device)[0], params.ae.training


def _dslr(params: Params, device: torch.device) -> tuple[TrainTask, TrainingParams]:
    """DSLR's adversarial stage (where the SLAM loss enters) on the first of `dslr.datasets`, from fresh weights."""
    from diffslam.experiments.dslr.pipeline import build_adversarial_task

    task = build_adversarial_task(params.dslr, params.range_images, params.slam, params.data.root,
                                  params.dslr.datasets[0], device)[0]
    return task, params.dslr.training


BUILDERS: dict[str, Callable[[Params, torch.device], tuple[TrainTask, TrainingParams]]] = {
    "gndnet": _gndnet, "ae": _ae, "dslr": _dslr}
TARGETS = {"gndnet": 2.5, "ae": 1.5, "dslr": 1.5}  # SLAM epoch / baseline epoch at most


def _override(item: str) -> tuple[str, object]:
    """'KEY=VALUE' -> (KEY, the YAML value); a `DataError` naming the item when there is no '='."""
    key, sep, value = item.partition("=")
    if not sep or not key:
        raise DataError(f"--set {item!r}: expected KEY=VALUE")
    return key, yaml.safe_load(value)


def load_weights(task: TrainTask, model: str, run: Path, device: torch.device) -> None:
    """Start `task` from a trained run folder: its `model.pt`, or for DSLR the whole stage-3 model (`dslr.pt`:
    its frozen autoencoder and discriminator too, not only the trained dynamic encoder)."""
    try:
        if model == "dslr":
            from diffslam.experiments.dslr.pipeline import load_translator

            task.dslr.load_state_dict(load_translator(run, device)[0].state_dict())
        else:
            task.model.load_state_dict(load_model_state(run, device)[0])
    except RuntimeError as err:  # torch's message: a header line, then the missing / unexpected / misfit keys
        lines = [line.strip() for line in str(err).splitlines() if line.strip()]
        detail = (lines[1] if len(lines) > 1 else lines[0])[:160] if lines else type(err).__name__
        raise DataError(f"{run}: not a trained {model} run of these params ({detail})") from None


def time_epochs(task: TrainTask, training: TrainingParams, epochs_each: int) -> dict[str, list[float]]:
    """Seconds of each of `epochs_each` baseline epochs, then of as many SLAM epochs, on one optimiser: wall
    time ("baseline", "slam") and this process's CPU time ("baseline_cpu", "slam_cpu"), which other jobs on a
    shared machine disturb far less than the wall time (at one torch thread on an idle machine they agree)."""
    optimiser, _ = build_optimiser(task.model.parameters(), training.optimiser)
    times: dict[str, list[float]] = {"baseline": [], "slam": [], "baseline_cpu": [], "slam_cpu": []}
    for kind in ("baseline", "slam"):
        for epoch in range(epochs_each):
            generator = seed_everything(epoch)
            tic, cpu = time.perf_counter(), time.process_time()
            train_epoch(task, optimiser, training, kind == "slam", generator)
            times[kind].append(time.perf_counter() - tic)
            times[f"{kind}_cpu"].append(time.process_time() - cpu)
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", choices=sorted(BUILDERS))
    parser.add_argument("--params", default=str(DEFAULT_PARAMS))
    parser.add_argument("--epochs-each", type=int, default=3)
    parser.add_argument("--cache", type=Path, default=None, help="folder of the reference cache (default: temporary)")
    parser.add_argument("--gamma", type=float, default=1.0,
                        help="the SLAM epochs' weight where the params say `gamma: auto` (it does not change the cost)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a dotted params key (YAML value), e.g. gndnet.slam.association=nearest")
    parser.add_argument("--init", type=Path, default=None,
                        help="a trained run folder to start from (its model.pt; DSLR: its dslr.pt)")
    args = parser.parse_args(argv)
    params = load_params(args.params)
    if args.set:
        params = with_overrides(params, dict(_override(item) for item in args.set))
    device = resolve_device(params.runtime)
    seed_everything(0)
    task, training = BUILDERS[args.model](params, device)
    if args.init is not None:
        load_weights(task, args.model, args.init, device)
    if isinstance(training.gamma, str):
        training = training.model_copy(update={"gamma": args.gamma})
    with tempfile.TemporaryDirectory() as tmp:
        tic = time.perf_counter()
        task.prepare_references((args.cache or Path(tmp)) / f"{args.model}_references.npz")
        built = time.perf_counter() - tic
    times = time_epochs(task, training, args.epochs_each)
    base, slam = statistics.mean(times["baseline"]), statistics.mean(times["slam"])
    print(f"model {args.model}  device {device}  torch threads {torch.get_num_threads()}  "
          f"epochs each {args.epochs_each}  weights {args.init or 'fresh'}")
    print(f"reference cache  {built:8.2f} s   (the SLAM stage's, before its first epoch: not timed below)")
    each = {k: " ".join(f"{t:.2f}" for t in v) for k, v in times.items()}
    base_cpu, slam_cpu = statistics.mean(times["baseline_cpu"]), statistics.mean(times["slam_cpu"])
    print(f"baseline epoch   {base:8.2f} s   (each: {each['baseline']}; CPU {base_cpu:.2f} s)")
    print(f"SLAM epoch       {slam:8.2f} s   (each: {each['slam']}; CPU {slam_cpu:.2f} s)")
    print(f"ratio SLAM/base  {slam / base:8.2f}   (target <= {TARGETS[args.model]}; overrides: "
          f"{', '.join(args.set) or 'none'}; load average {os.getloadavg()[0]:.2f})")
    print(f"ratio, CPU time  {slam_cpu / base_cpu:8.2f}   (this process's CPU seconds: less disturbed by other jobs)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except DiffslamError as err:
        sys.exit(f"bench_train: {err}")
