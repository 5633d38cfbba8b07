"""Navigation with an independent odometry: KISS-ICP (Vizzo et al., RA-L 2023) on sequences of point clouds.

Table 3 runs it on DSLR's translated static scans, on the raw dynamic scans and on the true static scans,
and compares each trajectory with the ground-truth poses. KISS-ICP is used through its Python API with its
pydantic configuration built here from `params.yaml` (no configuration file, no network).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterable
from concurrent.futures import Future, ProcessPoolExecutor

import numpy as np
from kiss_icp.config import KISSConfig
from kiss_icp.kiss_icp import KissICP
from tqdm import tqdm

from diffslam.cpu_pin import pinned_threads
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import NavigationParams


def kiss_config(params: NavigationParams) -> KISSConfig:
    """KISS-ICP's configuration from the `navigation` params (scans are not deskewed: frames are synchronous).

    Its registration sums the point-to-plane system with a TBB parallel reduction whose split varies from run to
    run on more than one thread (the poses then differ in the last digits every time); under the CPU pin it runs
    on the pin's threads (`diffslam.cpu_pin`: 1 by default, the same poses every run and on every machine),
    else on every core."""
    config = KISSConfig()
    config.registration.max_num_threads = pinned_threads() or 0
    config.data.max_range = params.max_range_m
    config.data.min_range = params.min_range_m
    config.data.deskew = False
    config.mapping.voxel_size = params.voxel_size_m
    config.mapping.max_points_per_voxel = params.max_points_per_voxel
    config.adaptive_threshold.initial_threshold = params.initial_threshold_m
    config.adaptive_threshold.min_motion_th = params.min_motion_th_m
    return config


def _valid_points(cloud: np.ndarray, index: int) -> np.ndarray:
    """(..., 3) points (organised or not) -> (N, 3) float64 without the origin placeholders of missing returns."""
    pts = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(pts).all():
        raise DataError(f"navigation: scan {index} holds NaN or inf points")
    pts = pts[np.abs(pts).sum(1) > 0]
    if len(pts) == 0:
        raise DataError(f"navigation: scan {index} holds no points")
    return pts


def kiss_icp_poses(scans: Iterable[np.ndarray], params: NavigationParams, desc: str = "KISS-ICP",
                   progress: bool = True) -> np.ndarray:
    """Run KISS-ICP over consecutive scans (each (..., 3) xyz metres in the sensor frame).

    Returns (T, 4, 4) float64 sensor-to-world poses, the first one identity. `progress`: a bar over the scans.
    """
    odometry = KissICP(kiss_config(params))
    poses = []
    for i, scan in enumerate(tqdm(scans, desc=desc, unit="scan", leave=False, disable=not progress)):
        odometry.register_frame(_valid_points(scan, i), np.empty(0))
        poses.append(odometry.last_pose.copy())
    if not poses:
        raise DataError("navigation: no scans given")
    return np.stack(poses)


class KissPool:
    """KISS-ICP on many sequences at once, each in one of `workers` processes
(`diffslam.workers.pinned_workers`).

    Why: one KISS-ICP sequence runs on the pin's one thread (the same poses on every machine), so a stage that
    registers some sixty sequences one after the other leaves the other cores idle. A worker runs exactly what
    `kiss_icp_poses` runs in the caller (a fresh odometry per sequence, the same threads), so the poses do not
    depend on the number of workers. With one worker the sequences run in the caller, no process started.
    Use as a context manager; `submit` returns a future of the (T, 4, 4) poses, a bar counts finished sequences.
    """

    def __init__(self, params: NavigationParams, workers: int, desc: str = "KISS-ICP sequences") -> None:
        self.params = params
        self.bar = tqdm(desc=desc, unit="sequence", total=0)
        self.executor = (ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
                         if workers > 1 else None)

    def submit(self, scans: np.ndarray, desc: str) -> Future:
        """Start KISS-ICP on `scans` ((T, ..., 3) xyz metres); its error, if any, is raised by `result()`."""
        self.bar.total += 1
        self.bar.refresh()
        if self.executor is None:
            future: Future = Future()
            try:
                future.set_result(kiss_icp_poses(scans, self.params, desc))
            except DataError as err:
                future.set_exception(err)
        else:
            future = self.executor.submit(kiss_icp_poses, scans, self.params, desc, False)
        future.add_done_callback(lambda _: self.bar.update())
        return future

    def __enter__(self) -> KissPool:
        return self

    def __exit__(self, *exc) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=exc[0] is None, cancel_futures=exc[0] is not None)
        self.bar.close()
