"""Table 3's primary odometry: classical frame-to-frame point-to-plane ICP (Open3D's `registration_icp`).

Each scan t is registered onto scan t-1 (point-to-plane, the family of the paper's own differentiable odometry
and of classical LiDAR odometry), from a constant-velocity initial guess (the previous step's motion), and the
steps are chained into sensor-to-world poses. Both clouds are cropped to `min_range_m`..`max_range_m` (range
from the sensor), downsampled to `voxel_size_m` voxels, and the target's normals are estimated from up to
`normal_neighbours` neighbours within `normal_radius_m`; correspondences farther apart than
`max_correspondence_m` are rejected. Unlike KISS-ICP's local map with its adaptive gate and robust kernel, this
odometry has no defence against what moves with the sensor: a vehicle keeping pace with the ego lies inside the
gate in consecutive scans and drags the estimate towards its own motion, the failure the paper (and DSLR) set
out to remove.

Open3D's parallel loops size themselves by the CPUs the process may run on, not by `OMP_NUM_THREADS`, and their
reductions then add up in an order that varies from run to run (three runs of one sequence gave three different
trajectories in their last bits, under `OMP_NUM_THREADS=1` too); KISS-ICP's TBB reductions split their work by the
CPUs allowed even on one thread (its poses changed with the affinity). So under the CPU pin's one thread both
odometries first bind the process to one CPU (`pin_odometry`, before Open3D is imported): the poses are then the
same on every run and on machines with any number of cores.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from tqdm import tqdm

from diffslam.cpu_pin import pinned_threads
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import FrameIcpParams


def bind_to_one_cpu() -> None:
    """Restrict this process to one of the CPUs it may run on (the one it runs on now, so that processes started
    side by side tend to keep different ones); nothing where it may run on one only or the system has no affinity."""
    if not hasattr(os, "sched_setaffinity"):
        return
    allowed = sorted(os.sched_getaffinity(0))
    if len(allowed) <= 1:
        return
    try:
        current = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[36])
    except (OSError, ValueError, IndexError):
        current = allowed[0]
    os.sched_setaffinity(0, {current if current in allowed else allowed[0]})


def pin_odometry() -> None:
    """Under the CPU pin's one thread, bind the process to one CPU (module docstring); else nothing."""
    if pinned_threads() == 1:
        bind_to_one_cpu()


def _open3d():
    """Open3D, imported on first use (a second of start-up for the commands that never register)."""
    import open3d

    return open3d


def valid_points(cloud: np.ndarray, index: int) -> np.ndarray:
    """(..., 3) points (organised or not) -> (N, 3) float64 without the origin placeholders of missing returns;
    a `DataError` naming scan `index` when it holds NaN or inf, or no point at all."""
    pts = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(pts).all():
        raise DataError(f"navigation: scan {index} holds NaN or inf points")
    pts = pts[np.abs(pts).sum(1) > 0]
    if len(pts) == 0:
        raise DataError(f"navigation: scan {index} holds no points")
    return pts


def _prepared_cloud(points: np.ndarray, params: FrameIcpParams, index: int):
    """An Open3D cloud of the (N, 3) points within the range window, voxel-downsampled, with normals."""
    o3d = _open3d()
    reach = np.linalg.norm(points, axis=1)
    kept = points[(reach >= params.min_range_m) & (reach <= params.max_range_m)]
    if len(kept) < 3:
        raise DataError(f"navigation: scan {index} holds {len(kept)} points within {params.min_range_m:g}-"
                        f"{params.max_range_m:g} m (at least 3 are needed)")
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(kept)).voxel_down_sample(params.voxel_size_m)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=params.normal_radius_m,
                                                                max_nn=params.normal_neighbours))
    return cloud


def frame_icp_poses(scans: Iterable[np.ndarray], params: FrameIcpParams, desc: str = "frame ICP",
                    progress: bool = True) -> np.ndarray:
    """Frame-to-frame point-to-plane ICP over consecutive scans (each (..., 3) xyz metres in the sensor frame,
    the origin where a pixel holds no return).

    Returns (T, 4, 4) float64 sensor-to-world poses, the first one the identity. `progress`: a bar over the scans.
    """
    pin_odometry()
    o3d = _open3d()
    reg = o3d.pipelines.registration
    estimation = reg.TransformationEstimationPointToPlane()
    criteria = reg.ICPConvergenceCriteria(max_iteration=params.max_iterations)
    poses, previous, step = [], None, np.eye(4)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        for i, scan in enumerate(tqdm(scans, desc=desc, unit="scan", leave=False, disable=not progress)):
            cloud = _prepared_cloud(valid_points(scan, i), params, i)
            if previous is None:
                poses.append(np.eye(4))
            else:
                guess = step if params.constant_velocity else np.eye(4)
                result = reg.registration_icp(cloud, previous, params.max_correspondence_m, guess, estimation,
                                              criteria)
                step = np.asarray(result.transformation, dtype=np.float64).copy()
                poses.append(poses[-1] @ step)
            previous = cloud
    if not poses:
        raise DataError("navigation: no scans given")
    return np.stack(poses)


__all__ = ["bind_to_one_cpu", "frame_icp_poses", "pin_odometry", "valid_points"]
