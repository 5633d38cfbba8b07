"""Trajectory metrics with evo's definitions: absolute (ATE/APE) and relative (RPE) pose errors.

Trajectories are (T, 4, 4) arrays of poses (sensor to world), associated by index. Statistics are evo's
rmse, mean, median, std, min, max; translation in metres, rotation in degrees.
APE: E_i = inv(P_est_i) P_ref_i after alignment; RPE: the error of the relative motions `delta` frames apart.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Literal

import numpy as np
from evo.core import metrics
from evo.core.geometry import GeometryException
from evo.core.trajectory import PosePath3D
from evo.tools import file_interface

from diffslam.errors import DataError

Alignment = Literal["se3", "sim3", "origin", "none"]
STATISTICS = ("rmse", "mean", "median", "std", "min", "max")


def _path(poses: np.ndarray, name: str) -> PosePath3D:
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise DataError(f"{name}: expected (T, 4, 4) poses, got shape {poses.shape}")
    if not np.isfinite(poses).all():
        raise DataError(f"{name}: poses hold NaN or inf")
    return PosePath3D(poses_se3=list(poses))


def _pair(est: np.ndarray, ref: np.ndarray) -> tuple[PosePath3D, PosePath3D]:
    est_path, ref_path = _path(est, "estimate"), _path(ref, "reference")
    if est_path.num_poses != ref_path.num_poses:
        raise DataError(f"estimate has {est_path.num_poses} poses but reference has {ref_path.num_poses}")
    if est_path.num_poses < 2:
        raise DataError("trajectories need at least 2 poses")
    return est_path, ref_path


def _stats(metric: metrics.PE) -> dict[str, float]:
    values = metric.get_all_statistics()
    return {k: float(values[k]) for k in STATISTICS}


def align(est: PosePath3D, ref: PosePath3D, alignment: Alignment) -> PosePath3D:
    """A copy of `est` aligned to `ref`: Umeyama on positions (se3, sim3 with scale), origin, or none."""
    est = copy.deepcopy(est)
    if alignment in ("se3", "sim3"):
        try:
            est.align(ref, correct_scale=alignment == "sim3")
        except GeometryException as err:
            raise DataError(f"{alignment} alignment impossible (collinear or too few positions): {err}") from None
    elif alignment == "origin":
        est.align_origin(ref)
    elif alignment != "none":
        raise DataError(f"unknown alignment '{alignment}' (se3, sim3, origin, none)")
    return est


def ate(est: np.ndarray, ref: np.ndarray, align_mode: Alignment = "se3") -> dict[str, dict[str, float]]:
    """Absolute trajectory error: {'trans': stats in m, 'rot': stats in deg} after `align_mode` alignment."""
    est_path, ref_path = _pair(est, ref)
    est_path = align(est_path, ref_path, align_mode)
    out = {}
    for key, relation in (("trans", metrics.PoseRelation.translation_part),
                          ("rot", metrics.PoseRelation.rotation_angle_deg)):
        ape = metrics.APE(relation)
        ape.process_data((ref_path, est_path))
        out[key] = _stats(ape)
    return out


def rpe(est: np.ndarray, ref: np.ndarray, delta: int = 1) -> dict[str, dict[str, float]]:
    """Relative pose error over pairs `delta` frames apart: {'trans': stats in m, 'rot': stats in deg}."""
    est_path, ref_path = _pair(est, ref)
    if delta < 1 or delta >= est_path.num_poses:
        raise DataError(f"RPE delta {delta} must be in [1, {est_path.num_poses - 1}]")
    out = {}
    for key, relation in (("trans", metrics.PoseRelation.translation_part),
                          ("rot", metrics.PoseRelation.rotation_angle_deg)):
        metric = metrics.RPE(relation, delta=delta, delta_unit=metrics.Unit.frames, all_pairs=False)
        metric.process_data((ref_path, est_path))
        out[key] = _stats(metric)
    return out


def trajectory_report(est: np.ndarray, ref: np.ndarray, align_mode: Alignment = "se3", delta: int = 1) -> dict:
    """Flat JSON-ready summary: ate_rmse_m, rpe_trans_rmse_m, rpe_rot_rmse_deg and every other statistic,
    named `{ate|ate_rot|rpe_trans|rpe_rot}_{statistic}_{m|deg}`."""
    a, r = ate(est, ref, align_mode), rpe(est, ref, delta)
    out: dict[str, float | str | int] = {"align": align_mode, "delta": delta, "poses": len(est)}
    for prefix, stats, unit in (("ate", a["trans"], "m"), ("ate_rot", a["rot"], "deg"),
                                ("rpe_trans", r["trans"], "m"), ("rpe_rot", r["rot"], "deg")):
        out.update({f"{prefix}_{k}_{unit}": v for k, v in stats.items()})
    return out


def read_poses(path: str | Path, fmt: Literal["kitti", "tum"] = "kitti") -> np.ndarray:
    """Read a KITTI (12 numbers a line) or TUM (t x y z qx qy qz qw) trajectory file -> (T, 4, 4)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such trajectory file")
    try:
        traj = (file_interface.read_kitti_poses_file(str(path)) if fmt == "kitti"
                else file_interface.read_tum_trajectory_file(str(path)))
    except Exception as err:  # evo raises its own FileInterfaceException and numpy errors
        raise DataError(f"{path}: not a valid {fmt} trajectory file: {err}") from None
    poses = np.stack(traj.poses_se3) if traj.num_poses else np.zeros((0, 4, 4))
    if len(poses) == 0 or not np.isfinite(poses).all():
        raise DataError(f"{path}: no poses, or poses with NaN/inf")
    return poses


def write_kitti_poses(path: str | Path, poses: np.ndarray) -> None:
    """Write (T, 4, 4) poses in KITTI format (the first three rows, 12 numbers a line), to `path` as given
    (callers wrap it in `diffslam.atomic.atomic_path`)."""
    rows = np.asarray(poses, dtype=np.float64)[:, :3, :].reshape(len(poses), 12)
    np.savetxt(path, rows, fmt="%.9e")
