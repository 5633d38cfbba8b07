"""Navigation with an independent odometry: KISS-ICP (Vizzo et al., RA-L 2023) on sequences of point clouds.

Table 3's second odometry (beside the frame-to-frame ICP of `frame_icp`): a robust local-map odometry that the
co-moving traffic barely misleads (a vehicle keeping pace with the ego lies outside its adaptive gate from its
own copies in the map, so it casts no vote; it still hides the static world behind it). KISS-ICP is used through
its Python API with its pydantic configuration built here from `params.yaml` (no configuration file, no network).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from kiss_icp.config import KISSConfig
from kiss_icp.kiss_icp import KissICP
from tqdm import tqdm

from diffslam.cpu_pin import pinned_threads
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import KissIcpParams
from diffslam.experiments.dslr.frame_icp import pin_odometry, valid_points


def kiss_config(params: KissIcpParams) -> KISSConfig:
    """KISS-ICP's configuration from the `navigation.kiss_icp` params (scans are not deskewed: frames are synchronous).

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


def kiss_icp_poses(scans: Iterable[np.ndarray], params: KissIcpParams, desc: str = "KISS-ICP",
                   progress: bool = True) -> np.ndarray:
    """Run KISS-ICP over consecutive scans (each (..., 3) xyz metres in the sensor frame).

    Returns (T, 4, 4) float64 sensor-to-world poses, the first one identity. `progress`: a bar over the scans.
    """
    pin_odometry()  # its reductions split by the CPUs allowed (frame_icp's docstring)
    odometry = KissICP(kiss_config(params))
    poses = []
    for i, scan in enumerate(tqdm(scans, desc=desc, unit="scan", leave=False, disable=not progress)):
        odometry.register_frame(valid_points(scan, i), np.empty(0))
        poses.append(odometry.last_pose.copy())
    if not poses:
        raise DataError("navigation: no scans given")
    return np.stack(poses)
