"""Which ICP association and normals should a model's SLAM branch use? Each choice's accuracy on a trained
baseline's outputs and targets of a validation sequence, with the branch's own odometry.

    OMP_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/studies/bench_slam_branch_choices.py MODEL RUN
        --sequence SEQ [--params params.yaml] [--frames 16]

e.g. `gndnet models/gndnet/baseline/seed0 --sequence 10`, `ae models/ae/carla64/baseline/seed0 --sequence 08`,
`dslr models/dslr/carla64/baseline/seed0 --sequence 08` (the validation blocks: GndNet's `gndnet.val_sequences`,
CARLA-64's run 08), so that the choice is made off the test runs. The scans are the model's outputs and targets
exactly as its SLAM branch sees them (`diffslam.experiments.slam_branch.outputs`, on `SEQ`); the odometry is
the branch's (`check.branch_trajectory`: sequential, constant-velocity guess) with the model's resolved ICP
parameters, then with each choice of `CHOICES` replacing some of them. For each choice and each side
(outputs, targets) it prints the median step-length error (the accuracy target: <= 20 %), heading error
(<= 0.5 deg) and full translation error against the true relative poses, and the odometry's seconds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import load_params
from diffslam.experiments.slam_branch.check import branch_trajectory, relative_truth, step_errors
from diffslam.experiments.slam_branch.outputs import MODELS, BranchRecord, model_record
from diffslam.slam import se3

CHOICES: dict[str, dict] = {
    "the model's own": {},
    "projective, 1 pixel": {"association": "projective", "window": 1},
    "projective, 3 x 3": {"association": "projective", "window": 3},
    "projective, 5 x 5": {"association": "projective", "window": 5},
    "projective, 7 x 7": {"association": "projective", "window": 7},
    "KD-tree nearest": {"association": "nearest"},
    "9 x 9 PCA normals": {"normal_window": 9},
    "20 iterations": {"iterations": 20},
    "5 iterations": {"iterations": 5},
    "pairs batched": {"pairs": "batched"},
    "batched, 5 iterations": {"pairs": "batched", "iterations": 5},
}
"""Choice name -> the `slam.icp` keys it sets on top of the model's resolved ICP parameters."""


def medians(record: BranchRecord, kind: str) -> tuple[np.ndarray, float]:
    """(median length error, heading error in degrees, translation error; seconds) of the branch's odometry on
    the record's outputs (kind "output") or targets ("target")."""
    points, weights = ((record.points, record.weights) if kind == "output"
                       else (record.target_points, record.target_weights))
    tic = time.perf_counter()
    poses = branch_trajectory(points, weights, record)
    seconds = time.perf_counter() - tic
    errors = step_errors(se3.inverse(poses[:-1]) @ poses[1:], relative_truth(record.poses))
    return np.median(errors, axis=0), seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", choices=MODELS)
    parser.add_argument("run", type=Path, help="the trained baseline's run folder")
    parser.add_argument("--sequence", required=True, help="a validation sequence of the model's data set")
    parser.add_argument("--params", default=str(DEFAULT_PARAMS))
    parser.add_argument("--frames", type=int, default=16)
    args = parser.parse_args(argv)
    p = load_params(args.params)
    record = model_record(p.ae, p.gndnet, p.range_images, p.slam, p.data.root, args.model, args.run, args.frames,
                          args.sequence)
    print(f"{args.model} {record.dataset}/{record.sequence}, {len(record.poses)} scans, run {args.run}; the model's "
          f"own ICP: association {record.icp.association}, window {record.icp.window}, normals "
          f"{record.icp.organised_normals} {record.icp.normal_window}, {record.icp.iterations} iterations")
    print(f"{'choice':22} {'outputs: length':>15} {'heading':>8} {'transl.':>8} {'s':>5} | "
          f"{'targets: length':>15} {'heading':>8} {'transl.':>8} {'s':>5}")
    for name, update in CHOICES.items():
        choice = BranchRecord(**{**record.__dict__, "icp": record.icp.model_copy(update=update)})
        cells = []
        for kind in ("output", "target"):
            (length, heading, translation), seconds = medians(choice, kind)
            cells.append(f"{100 * length:14.1f}% {heading:7.2f}° {100 * translation:7.1f}% {seconds:5.2f}")
        print(f"{name:22} " + " | ".join(cells), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
