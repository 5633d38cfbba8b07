"""Trajectory metrics with evo's definitions: absolute (ATE/APE) and relative (RPE) pose errors.

Trajectories are (T, 4, 4) arrays of poses (sensor to world), associated by index; TUM files carry timestamps,
and `associate` pairs their poses by time first, as evo does (each pose of the shorter trajectory with the
nearest stamp of the other, within `MAX_TIME_DIFF_S`). Statistics are evo's rmse, mean, median, std, min, max;
translation in metres, rotation in degrees.
APE: E_i = inv(P_est_i) P_ref_i after alignment; RPE: the error of the relative motions `delta` frames apart.

Every pose must be rigid: a rotation part within `ROTATION_TOL` of orthonormal with determinant +1 (rounding
in a text file) is projected onto the nearest rotation, anything further is a `DataError` naming the file (or
the trajectory) and the line (or pose); evo itself would fail deep inside on such a pose.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Literal

import numpy as np
from evo.core import metrics
from evo.core.geometry import GeometryException
from evo.core.trajectory import PosePath3D

from diffslam.data.validate import MAX_COORDINATE
from diffslam.errors import DataError

Alignment = Literal["se3", "sim3", "origin", "none"]
STATISTICS = ("rmse", "mean", "median", "std", "min", "max")
ROTATION_TOL = 1e-3
MAX_TIME_DIFF_S = 0.01
"""Largest |t_est - t_ref| (seconds) of two TUM poses taken as the same instant (evo's default `t_max_diff`)."""
MIN_MATCHED_SHARE = 0.5
"""Fewest matched poses, as a share of the shorter trajectory: below it the trajectories hardly overlap in time
(shifted stamps, another run) and their errors would measure the association, not the estimate."""
"""Largest |R^T R - I| (max entry) and |det R - 1| of a pose that is taken as a rounded rotation."""


def rigid_poses(poses: np.ndarray, name: str, labels: list[str] | None = None) -> np.ndarray:
    """(T, 4, 4) float64 copies of `poses` with their rotations projected onto SO(3); `DataError` naming `name`
    and the pose's label (default "pose i") when one is not finite, not rigid or too far away."""
    poses = np.array(poses, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise DataError(f"{name}: expected (T, 4, 4) poses, got shape {poses.shape}")
    labels = labels or [f"pose {i}" for i in range(len(poses))]
    bad = ~np.isfinite(poses).all(axis=(1, 2))
    if bad.any():
        raise DataError(f"{name}: {labels[int(np.argmax(bad))]}: poses hold NaN or inf")
    far = np.abs(poses[:, :3, 3]).max(axis=1, initial=0) > MAX_COORDINATE
    if far.any():
        raise DataError(f"{name}: {labels[int(np.argmax(far))]}: position beyond {MAX_COORDINATE:.0e} m")
    rot = poses[:, :3, :3]
    gram = np.abs(np.transpose(rot, (0, 2, 1)) @ rot - np.eye(3)).max(axis=(1, 2), initial=0)
    det = np.linalg.det(rot) if len(rot) else np.zeros(0)
    row = np.abs(poses[:, 3] - [0, 0, 0, 1]).max(axis=1, initial=0)
    bad = (gram > ROTATION_TOL) | (np.abs(det - 1) > ROTATION_TOL) | (row > 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise DataError(f"{name}: {labels[i]}: not a rigid transform (|R^T R - I| = {gram[i]:.3g}, det R = "
                        f"{det[i]:.6g}, last row {poses[i, 3].tolist()})")
    u, _, vt = np.linalg.svd(rot)
    poses[:, :3, :3] = u @ vt
    return poses


def _path(poses: np.ndarray, name: str) -> PosePath3D:
    return PosePath3D(poses_se3=list(rigid_poses(poses, name)))


def _pair(est: np.ndarray, ref: np.ndarray, names: tuple[str, str]) -> tuple[PosePath3D, PosePath3D]:
    est_path, ref_path = _path(est, names[0]), _path(ref, names[1])
    if est_path.num_poses != ref_path.num_poses:
        raise DataError(f"{names[0]} has {est_path.num_poses} poses but {names[1]} has {ref_path.num_poses}")
    if est_path.num_poses < 2:
        raise DataError(f"{names[0]}, {names[1]}: trajectories need at least 2 poses")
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


NAMES = ("estimate", "reference")


def ate(est: np.ndarray, ref: np.ndarray, align_mode: Alignment = "se3",
        names: tuple[str, str] = NAMES) -> dict[str, dict[str, float]]:
    """Absolute trajectory error: {'trans': stats in m, 'rot': stats in deg} after `align_mode` alignment.
    `names` (e.g. the files) name the trajectories in errors."""
    est_path, ref_path = _pair(est, ref, names)
    est_path = align(est_path, ref_path, align_mode)
    out = {}
    for key, relation in (("trans", metrics.PoseRelation.translation_part),
                          ("rot", metrics.PoseRelation.rotation_angle_deg)):
        ape = metrics.APE(relation)
        ape.process_data((ref_path, est_path))
        out[key] = _stats(ape)
    return out


def rpe(est: np.ndarray, ref: np.ndarray, delta: int = 1,
        names: tuple[str, str] = NAMES) -> dict[str, dict[str, float]]:
    """Relative pose error over pairs `delta` frames apart: {'trans': stats in m, 'rot': stats in deg}."""
    est_path, ref_path = _pair(est, ref, names)
    if delta < 1 or delta >= est_path.num_poses:
        raise DataError(f"RPE delta {delta} must be in [1, {est_path.num_poses - 1}]")
    out = {}
    for key, relation in (("trans", metrics.PoseRelation.translation_part),
                          ("rot", metrics.PoseRelation.rotation_angle_deg)):
        metric = metrics.RPE(relation, delta=delta, delta_unit=metrics.Unit.frames, all_pairs=False)
        metric.process_data((ref_path, est_path))
        out[key] = _stats(metric)
    return out


def trajectory_report(est: np.ndarray, ref: np.ndarray, align_mode: Alignment = "se3", delta: int = 1,
                      names: tuple[str, str] = NAMES) -> dict:
    """Flat JSON-ready summary: ate_rmse_m, rpe_trans_rmse_m, rpe_rot_rmse_deg and every other statistic,
    named `{ate|ate_rot|rpe_trans|rpe_rot}_{statistic}_{m|deg}`."""
    a, r = ate(est, ref, align_mode, names), rpe(est, ref, delta, names)
    out: dict[str, float | str | int] = {"align": align_mode, "delta": delta, "poses": len(est)}
    for prefix, stats, unit in (("ate", a["trans"], "m"), ("ate_rot", a["rot"], "deg"),
                                ("rpe_trans", r["trans"], "m"), ("rpe_rot", r["rot"], "deg")):
        out.update({f"{prefix}_{k}_{unit}": v for k, v in stats.items()})
    return out


def _tum_rows_to_poses(rows: np.ndarray, path: Path, lines: list[int]) -> np.ndarray:
    """t x y z qx qy qz qw rows -> (T, 4, 4); `DataError` naming the line of a quaternion that is not unit."""
    q = rows[:, 4:8]
    norm = np.linalg.norm(q, axis=1)
    bad = np.abs(norm - 1) > ROTATION_TOL
    if bad.any():
        i = int(np.argmax(bad))
        raise DataError(f"{path}: line {lines[i]}: quaternion of norm {norm[i]:.6g}, not a unit quaternion")
    x, y, z, w = (q / norm[:, None]).T
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :3] = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], 1)
    poses[:, :3, 3] = rows[:, 1:4]
    return poses


def _read_rows(path: Path, fmt: str) -> tuple[np.ndarray, list[int]]:
    """(rows of numbers, their line numbers) of a KITTI (12 a line) or TUM (8 a line) file; blank lines and
    lines starting with '#' skipped; `DataError` naming the file and line otherwise."""
    if not path.is_file():
        raise DataError(f"{path}: no such trajectory file")
    if fmt not in ("kitti", "tum"):
        raise DataError(f"{path}: unknown trajectory format '{fmt}' (kitti, tum)")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: not a readable text file ({err})") from None
    width = 12 if fmt == "kitti" else 8
    rows, lines = [], []
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if len(words) != width:
            raise DataError(f"{path}: line {number}: {len(words)} numbers, a {fmt} pose has {width}")
        try:
            values = [float(w) for w in words]
        except ValueError:
            raise DataError(f"{path}: line {number}: not numbers ({line.strip()[:60]!r})") from None
        if not np.isfinite(values).all():
            raise DataError(f"{path}: line {number}: NaN or inf")
        rows.append(values)
        lines.append(number)
    if not rows:
        raise DataError(f"{path}: no poses")
    return np.array(rows), lines


def read_tum(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(stamps (T,) in seconds, (T, 4, 4) rigid poses) of a TUM file (t x y z qx qy qz qw a line); `DataError`
    naming the line where a timestamp is not after the one before (lines out of time order)."""
    path = Path(path)
    table, lines = _read_rows(path, "tum")
    stamps = table[:, 0]
    back = np.flatnonzero(np.diff(stamps) <= 0)
    if len(back):
        i = int(back[0]) + 1
        raise DataError(f"{path}: line {lines[i]}: timestamp {stamps[i]:.6f} is not after line {lines[i - 1]}'s "
                        f"{stamps[i - 1]:.6f} (TUM poses must be in time order, each stamp once)")
    return stamps, rigid_poses(_tum_rows_to_poses(table, path, lines), str(path), [f"line {n}" for n in lines])


def associate(stamps_est: np.ndarray, stamps_ref: np.ndarray, names: tuple[str, str] = NAMES,
              max_diff: float = MAX_TIME_DIFF_S) -> tuple[np.ndarray, np.ndarray]:
    """Indices (into est, into ref) of the poses paired by time, evo's association: each stamp of the shorter
    trajectory with the nearest stamp of the other when within `max_diff` seconds. `DataError` naming both
    trajectories when fewer than 2, or fewer than `MIN_MATCHED_SHARE` of the shorter one's poses, match."""
    if not np.isfinite(max_diff) or max_diff < 0:
        raise DataError(f"maximum time difference {max_diff} s: must be a finite number >= 0")
    swap = len(stamps_est) > len(stamps_ref)
    short, other = (stamps_ref, stamps_est) if swap else (stamps_est, stamps_ref)
    nearest = np.clip(np.searchsorted(other, short), 1, max(len(other) - 1, 1))
    nearest = np.where(np.abs(other[nearest - 1] - short) <= np.abs(other[nearest] - short), nearest - 1, nearest)
    if len(other) == 1:
        nearest = np.zeros(len(short), dtype=int)
    matched = np.flatnonzero(np.abs(other[nearest] - short) <= max_diff)
    need = max(2, int(np.ceil(MIN_MATCHED_SHARE * len(short))))
    if len(matched) < need:
        raise DataError(f"{names[0]}, {names[1]}: {len(matched)} of {len(short)} poses matched by timestamp within "
                        f"{max_diff:g} s; at least {need} are needed (do the trajectories cover the same time?)")
    first, second = matched, nearest[matched]
    return (second, first) if swap else (first, second)


def read_poses(path: str | Path, fmt: Literal["kitti", "tum"] = "kitti") -> np.ndarray:
    """Read a KITTI (12 numbers a line: the 3 x 4 pose, row-major) or TUM (t x y z qx qy qz qw, `read_tum`)
    trajectory file -> (T, 4, 4) rigid poses. Blank lines and lines starting with '#' are skipped; any other
    problem is a `DataError` naming the file and the line."""
    path = Path(path)
    if fmt == "tum":
        return read_tum(path)[1]
    table, lines = _read_rows(path, fmt)
    poses = np.tile(np.eye(4), (len(table), 1, 1))
    poses[:, :3] = table.reshape(-1, 3, 4)
    return rigid_poses(poses, str(path), [f"line {n}" for n in lines])


def write_kitti_poses(path: str | Path, poses: np.ndarray) -> None:
    """Write (T, 4, 4) poses in KITTI format (the first three rows, 12 numbers a line), to `path` as given
    (callers wrap it in `diffslam.atomic.atomic_path`)."""
    rows = np.asarray(poses, dtype=np.float64)[:, :3, :].reshape(len(poses), 12)
    np.savetxt(path, rows, fmt="%.9e")
