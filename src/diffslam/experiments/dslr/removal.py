"""What a practitioner would use instead of a learned translator: dynamic-point removal from a scan sequence.

Both methods label the points of a sequence of organised scans dynamic or static, given the sensor poses that
an odometry (`navigation.removal_poses`: KISS-ICP by default, or the frame-to-frame ICP) estimates on the dynamic
scans themselves (never the true poses: a method that needs them could not run on a new drive); the points
labelled dynamic are then deleted (their pixels set to no return). Only the scans' real returns (`valid`, never
the hole fill's copies) enter the maps, the odometry and the labels:

- `dufomap`: DUFOMap (Duberg et al., RA-L 2024, the `dufomap` package): every scan's rays are integrated into
  a voxel map of free and occupied space; points in space that some ray has seen through are dynamic.
- `visibility`: a range-image visibility check in the manner of Removert (Kim and Kim, IROS 2020): a point of
  frame t is dynamic when, in at least `min_votes` of its neighbouring frames t +- 1..`neighbours`, the rays
  of the 3 x 3 pixels around it all reach more than `margin_m` + `margin_rel` x its range beyond it (the
  neighbour saw through it).

Neither can remove what never moves out of the way: a parked car, or a vehicle that drives with the ego, is
never seen through. That is the point of the references: they show what a geometric method gets on this
benchmark's dynamic objects, beside the oracles and the learned translators.
"""

from __future__ import annotations

import contextlib
import logging
import os

import numpy as np
import torch
from scipy.ndimage import minimum_filter

from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import NavigationParams, RemovalParams
from diffslam.experiments.dslr.frame_icp import frame_icp_poses
from diffslam.experiments.dslr.kiss_icp import kiss_icp_poses

log = logging.getLogger(__name__)
METHODS = ("dufomap", "visibility")


class RemovalFailed(DataError):
    """A removal method could not run on a sequence (e.g. the odometry gave it no usable poses)."""


def estimated_poses(points: np.ndarray, nav: NavigationParams, desc: str) -> np.ndarray:
    """(T, 4, 4) poses of the (T, h, w, 3) metric scans (origin where no return) by the odometry
    `nav.removal_poses`; `RemovalFailed` naming the reason when it cannot track them (no points, non-finite
    poses)."""
    odometry = {"kiss_icp": kiss_icp_poses, "frame_icp": frame_icp_poses}[nav.removal_poses]
    try:
        poses = odometry(points, getattr(nav, nav.removal_poses), desc=f"{desc} {nav.removal_poses}")
    except DataError as err:
        raise RemovalFailed(f"no poses: {nav.removal_poses} failed ({err})") from None
    if not np.isfinite(poses).all():
        raise RemovalFailed(f"no poses: {nav.removal_poses} returned non-finite poses")
    return poses


@contextlib.contextmanager
def _quiet_stderr():
    """Silence the C++ library's glog lines on file descriptor 2 for the block (they would flood the logs)."""
    saved = os.dup(2)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def dufomap_dynamic(points: np.ndarray, valid: np.ndarray, poses: np.ndarray, params: RemovalParams) -> np.ndarray:
    """(T, h, w) bool: DUFOMap's dynamic labels of the returns `valid` (T, h, w) of the (T, h, w, 3) sensor-frame
    scans, integrated at sensor-to-world `poses` (T, 4, 4)."""
    try:
        from dufomap import dufomap
    except ImportError as err:  # the package is a locked dependency; a broken install says so here
        raise RemovalFailed(f"the dufomap package cannot be imported ({err})") from None
    p = params.dufomap
    out = np.zeros(valid.shape, dtype=bool)
    with _quiet_stderr():
        mapper = dufomap(p.resolution_m, p.inflate_hits_m, p.inflate_unknown, num_threads=1)
        clouds = [np.ascontiguousarray(points[t][valid[t]], dtype=np.float32) for t in range(len(points))]
        for cloud, pose in zip(clouds, poses, strict=True):
            mapper.run(cloud, pose, cloud_transform=True)
        mapper.oncePropagateCluster(if_propagate=True, if_cluster=False)
        for t, (cloud, pose) in enumerate(zip(clouds, poses, strict=True)):
            out[t][valid[t]] = mapper.segment(cloud, pose, cloud_transform=True).astype(bool)
    return out


def visibility_dynamic(points: np.ndarray, valid: np.ndarray, poses: np.ndarray, projection: SphericalProjection,
                       params: RemovalParams) -> np.ndarray:
    """(T, h, w) bool: the visibility check's dynamic labels of the returns `valid` (T, h, w) of the (T, h, w, 3)
    sensor-frame scans at `poses` (T, 4, 4), each neighbour's range image on the model-input beam model
    `projection` (h rows, w columns)."""
    p = params.visibility
    n = len(points)
    ranges = np.where(valid, np.linalg.norm(points, axis=-1), np.inf)
    # the nearest return within each pixel's 3 x 3 window (columns wrap around): a point counts as seen through
    # only where the whole window sees beyond it, so that the pixel grid's sampling of a grazing surface at
    # another range is no evidence
    nearest = minimum_filter(ranges, size=(1, 3, 3), mode=("nearest", "nearest", "wrap"))
    votes = np.zeros(valid.shape, dtype=np.int64)
    for t in range(n):
        own = points[t][valid[t]]
        for k in range(max(0, t - p.neighbours), min(n, t + p.neighbours + 1)):
            if k == t:
                continue
            rel = np.linalg.inv(poses[k]) @ poses[t]
            in_k = own @ rel[:3, :3].T + rel[:3, 3]
            row, col, rng = projection.project(torch.from_numpy(in_k))
            row, col, rng = row.numpy(), col.numpy(), rng.numpy()
            seen = row >= 0
            beyond = np.zeros(len(own), dtype=bool)
            r_k = nearest[k][row[seen], col[seen]]
            beyond[seen] = np.isfinite(r_k) & (r_k > rng[seen] + p.margin_m + p.margin_rel * rng[seen])
            votes[t][valid[t]] += beyond
    return votes >= p.min_votes


def remove_dynamic(method: str, points: np.ndarray, valid: np.ndarray, projection: SphericalProjection,
                   nav: NavigationParams, params: RemovalParams, desc: str = "",
                   poses: np.ndarray | None = None) -> np.ndarray:
    """(T, h, w) bool labels of `method` (one of METHODS) on the (T, h, w, 3) metric scans and their real returns
    `valid`, with the `navigation.removal_poses` odometry's poses on those scans (`poses`, when already estimated
    on them); `RemovalFailed` with the reason when it cannot run."""
    if poses is None:
        poses = estimated_poses(np.where(valid[..., None], points, 0.0), nav, desc or method)
    elif not np.isfinite(poses).all():
        raise RemovalFailed("no poses: the odometry returned non-finite poses")
    if method == "dufomap":
        return dufomap_dynamic(points, valid, poses, params)
    if method == "visibility":
        return visibility_dynamic(points, valid, poses, projection, params)
    raise DataError(f"unknown dynamic-removal method '{method}' (one of {METHODS})")


__all__ = ["METHODS", "RemovalFailed", "dufomap_dynamic", "estimated_poses", "remove_dynamic", "visibility_dynamic"]
