"""Does the SLAM branch see the true motion on a model's outputs? The SLAM-branch accuracy check, per trained baseline.

The branch's odometry (`diffslam.slam.odometry` with the model's own ICP parameters: sequential, each scan
registered to the previous one from the constant-velocity guess) runs over a `BranchRecord`'s output scans
and over its target scans; each consecutive step is compared with the true relative sensor pose:
  length error   = | |t_est| - |t_true| | / |t_true|   (a fraction; the accuracy target: median <= 0.20)
  heading error  = |yaw_est - yaw_true|, degrees        (the accuracy target: median <= 0.5 deg)
  translation error = |t_est - t_true| / |t_true|      (for reference)
The result per model (`check_record`) holds the trajectories (truth, SLAM branch on the targets, on the
outputs; (T, 3) positions in metres in the first scan's frame, all from the same start), the per-step errors
of both, their medians and whether each median meets its target. Non-finite numbers are written as null.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch

from diffslam.config.slam import SlamParams
from diffslam.errors import ParamsError
from diffslam.experiments.ae.config import AEParams
from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.range_images.config import RangeImageParams
from diffslam.experiments.slam_branch.outputs import MODELS, BranchRecord, model_record
from diffslam.experiments.slam_branch.tables import HEADING_DEG, LENGTH
from diffslam.slam import odometry, se3

LENGTH_TARGET, HEADING_TARGET_DEG = LENGTH, HEADING_DEG
"""The accuracy targets (declared in `slam_branch.tables`): median step-length error (a fraction of the true
step length) and median heading error (degrees) at most these."""
ERRORS = ("length", "heading_deg", "translation")
"""The per-step errors of `step_errors`, in its column order."""


def relative_truth(poses: np.ndarray) -> torch.Tensor:
    """(T, 4, 4) sensor-to-world poses -> (T-1, 4, 4) float64 motion of scan t into the frame of scan t-1."""
    p = torch.as_tensor(np.asarray(poses)).double()
    return se3.inverse(p[:-1]) @ p[1:]


def step_errors(est: torch.Tensor, truth: torch.Tensor) -> np.ndarray:
    """(P, 4, 4) estimated and true steps -> (P, 3): length error (fraction), heading error (deg), full
    translation error (fraction of the true step length)."""
    est, truth = est.double(), truth.double()
    length = truth[:, :3, 3].norm(dim=-1).clamp_min(1e-9)
    d_len = (est[:, :3, 3].norm(dim=-1) - length).abs() / length
    yaw = torch.atan2(est[:, 1, 0], est[:, 0, 0]) - torch.atan2(truth[:, 1, 0], truth[:, 0, 0])
    d_yaw = torch.rad2deg(torch.atan2(torch.sin(yaw), torch.cos(yaw)).abs())
    d_t = (est[:, :3, 3] - truth[:, :3, 3]).norm(dim=-1) / length
    return torch.stack((d_len, d_yaw, d_t), -1).numpy()


def branch_trajectory(points: np.ndarray, weights: np.ndarray, record: BranchRecord) -> torch.Tensor:
    """(T, 4, 4) float64 poses in the first scan's frame: the branch's odometry over (T, H, W, 3) points with
    (T, H, W) weights, with the record's ICP parameters and projection (no gradient)."""
    scans = torch.from_numpy(np.ascontiguousarray(points)).float()[None]
    w = torch.from_numpy(np.ascontiguousarray(weights)).float()[None]
    with torch.no_grad():
        poses = odometry(scans, w, config=record.icp, projection=record.projection)
    return poses[0].double()


def _number(x: float) -> float | None:
    return float(x) if math.isfinite(float(x)) else None


def _numbers(values) -> list:
    return [_number(v) for v in np.asarray(values, dtype=np.float64).ravel()]


def _positions(poses: torch.Tensor) -> list[list[float | None]]:
    return [_numbers(row) for row in poses[:, :3, 3].numpy()]


def _met(value: float | None, target: float) -> bool:
    return value is not None and value <= target


def check_record(record: BranchRecord) -> dict:
    """The SLAM-branch accuracy check of one model (see the module docstring); a JSON-ready dict."""
    frames = len(record.poses)
    if frames < 2 or record.points.shape[0] != frames or record.target_points.shape[0] != frames:
        raise ParamsError(f"{record.model}: needs at least 2 scans with one pose each, got {record.points.shape[0]} "
                          f"scans and {frames} poses")
    truth_steps = relative_truth(record.poses)
    p = torch.as_tensor(record.poses).double()
    truth = se3.inverse(p[:1]) @ p
    entry: dict = {"model": record.model, "dataset": record.dataset, "sequence": record.sequence, "run": record.run,
                   "frames": frames, "frame_step": record.frame_step, "icp": record.icp.model_dump(),
                   "true_step_m": _numbers(truth_steps[:, :3, 3].norm(dim=-1).numpy()),
                   "trajectories": {"truth": _positions(truth)}, "steps": {}, "median": {}, "met": {}}
    for kind, points, weights in (("target", record.target_points, record.target_weights),
                                  ("output", record.points, record.weights)):
        poses = branch_trajectory(points, weights, record)
        errors = step_errors(se3.inverse(poses[:-1]) @ poses[1:], truth_steps)
        medians = {name: _number(np.median(errors[:, k])) for k, name in enumerate(ERRORS)}
        entry["trajectories"][kind] = _positions(poses)
        entry["steps"][kind] = {name: _numbers(errors[:, k]) for k, name in enumerate(ERRORS)}
        entry["median"][kind] = medians
        entry["met"][kind] = {"length": _met(medians["length"], LENGTH_TARGET),
                              "heading": _met(medians["heading_deg"], HEADING_TARGET_DEG)}
    return entry


def check_frames(frames: int) -> int:
    """`frames` if it is at least 2 (one step); a `ParamsError` naming the option otherwise."""
    if frames < 2:
        raise ParamsError(f"--frames: {frames} scans give no step; give at least 2")
    return frames


def slam_branch_check(ae: AEParams, gndnet: GndNetParams, ranges: RangeImageParams, slam: SlamParams,
                      root: str | Path, runs: dict[str, str | Path], frames: int) -> dict:
    """The SLAM-branch accuracy check of every model of `runs` ({model: run folder}, models of `MODELS`) on the first
    `frames` scans of its first test sequence: {"targets": ..., "frames": ..., "models": {model: entry}}. The
    sections and the data root (`data.root`) are `model_record`'s."""
    check_frames(frames)
    unknown = sorted(set(runs) - set(MODELS))
    if unknown:
        raise ParamsError(f"no SLAM-branch check for {unknown} (known: {', '.join(MODELS)})")
    models = {model: check_record(model_record(ae, gndnet, ranges, slam, root, model, runs[model], frames))
              for model in MODELS if model in runs}
    return {"what": "the SLAM branch's odometry (each model's own ICP parameters) on the model's outputs and on "
                    "its targets, each step against the true relative pose",
            "targets": {"length": LENGTH_TARGET, "heading_deg": HEADING_TARGET_DEG}, "frames": frames,
            "models": models}


def summary_line(model: str, entry: dict) -> str:
    """One line of medians for the command's output, e.g. 'ae carla64/09 (4 scans): outputs length 3.1 % ...'."""
    def part(kind: str) -> str:
        m = entry["median"][kind]
        length = "n/a" if m["length"] is None else f"{100 * m['length']:.1f} %"
        heading = "n/a" if m["heading_deg"] is None else f"{m['heading_deg']:.3f} deg"
        return f"{kind}s length {length}, heading {heading}"

    return (f"{model} {entry['dataset']}/{entry['sequence']} ({entry['frames']} scans): {part('output')}; "
            f"{part('target')} (targets: median length <= {100 * LENGTH_TARGET:.0f} %, "
            f"heading <= {HEADING_TARGET_DEG} deg)")
