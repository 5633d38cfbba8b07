"""A tiny paired benchmark on disk for the DSLR / AE_lidar / navigation tests: a box-shaped street.

The sensor drives along x on a ground plane between rows of box buildings with gaps, and pillars; the dynamic scans add
a box-shaped occluder near the sensor. Ray casting is exact (planes and axis-aligned boxes), so consecutive
scans register well and odometry on them is meaningful.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from diffslam.data.benchmark import Sequence, save_sequence, write_meta
from diffslam.data.frame import DYNAMIC
from diffslam.data.projection import SphericalProjection

PROJECTION = SphericalProjection.uniform(8, 4.0, -20.0, 64)
PILLARS = [(4.0 * i + (1.3 * i) % 2, 5.0 if i % 2 else -6.0) for i in range(-4, 16)]
BUILDINGS = [((10.0 * k, 8.0, -2.0), (10.0 * k + 7.0, 12.0, 6.0)) for k in range(-3, 8)] + [
    ((10.0 * k + 5.0, -13.0, -2.0), (10.0 * k + 11.0, -9.0, 6.0)) for k in range(-3, 8)]
SMALL_CROP = {"row_start": 0, "row_stop": 8, "column_step": 2}
SMALL_MODEL = {"base_channels": 4, "stages": 3, "latent": 8}
SMALL_BRANCH = {"window": 3, "windows_per_batch": 2, "max_windows_per_epoch": 2, "pixel_stride": 1}


def schedule(epochs: int, warmup: int, every: int) -> dict:
    """A `training` params group: Adam 1e-3, batches of 4."""
    return {"epochs": epochs, "warmup_epochs": warmup, "slam_every": every, "batch_size": 4,
            "optimiser": {"name": "adam", "lr": 1e-3, "weight_decay": 0.0}}


def stage(epochs: int) -> dict:
    """A pretraining-stage params group (no SLAM schedule): Adam 1e-3, batches of 4."""
    return {"epochs": epochs, "batch_size": 4, "optimiser": {"name": "adam", "lr": 1e-3, "weight_decay": 0.0}}


def small_params(root: Path, datasets: tuple[str, ...] = ("carla64",), seeds: tuple[int, ...] = (0,)) -> dict:
    """Params (as a dict) for tiny AE_lidar / DSLR runs on sets made by `make_set` under `root`."""
    pre = {"crop": dict.fromkeys(("carla64", "ard16", "kitti"), SMALL_CROP), "min_planar_radius_m": 1.0}
    return {
        "data": {"root": str(root)},
        "range_images": {"preprocess": pre, "model": SMALL_MODEL, "slam": SMALL_BRANCH},
        "dslr": {"datasets": list(datasets), "seeds": list(seeds), "max_train_frames": 16, "max_eval_frames": 8,
                 "autoencoder": stage(1), "pair_discriminator": stage(1), "training": schedule(3, 1, 1)},
        "ae": {"seeds": list(seeds), "max_train_frames": 16, "max_eval_frames": 8, "training": schedule(3, 1, 1)},
        "navigation": {"runs": {"carla64": ["0"]}, "kiss_icp": {"voxel_size_m": 0.5}},
    }


def _ray_box(origin: np.ndarray, dirs: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Entry distance of rays into an axis-aligned box (inf where missed)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - origin) / dirs, (hi - origin) / dirs
    near = np.nanmax(np.minimum(t1, t2), axis=-1)
    far = np.nanmin(np.maximum(t1, t2), axis=-1)
    return np.where((far >= near) & (near > 0), near, np.inf)


def _cast(pose: np.ndarray, dynamic: bool, projection: SphericalProjection) -> np.ndarray:
    dirs = projection.ray_directions(torch.zeros((), dtype=torch.float64)).numpy() @ pose[:3, :3].T
    origin = pose[:3, 3]
    t = np.full(dirs.shape[:2], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        ti = (-1.7 - origin[2]) / dirs[..., 2]
        t = np.where(ti > 0, ti, t)
    for lo, hi in BUILDINGS:
        t = np.minimum(t, _ray_box(origin, dirs, np.array(lo), np.array(hi)))
    for x, y in PILLARS:
        t = np.minimum(t, _ray_box(origin, dirs, np.array([x - 1.0, y - 1.0, -2.0]), np.array([x + 1.0, y + 1.0, 3.0])))
    if dynamic:
        lo = origin + np.array([3.0, 1.0, -2.0])
        t = np.minimum(t, _ray_box(origin, dirs, lo, lo + np.array([4.0, 1.8, 3.5])))
    return np.where(np.isfinite(t) & (t < 60.0), t, 0.0).astype(np.float32)




def make_sequence(name: str, frames: int, start_x: float = 0.0,
                  projection: SphericalProjection = PROJECTION) -> Sequence:
    """A run of `frames` sweeps, 0.5 m apart, with a slow yaw (0.02 rad a frame)."""
    poses = np.tile(np.eye(4), (frames, 1, 1))
    for i in range(frames):
        yaw = 0.02 * i
        poses[i, :2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        poses[i, :3, 3] = [start_x + 0.5 * i, 0.1 * i, 0.0]
    dirs = projection.ray_directions(torch.zeros((), dtype=torch.float64)).numpy()

    def organised(dynamic: bool) -> np.ndarray:
        ranges = np.stack([_cast(p, dynamic, projection) for p in poses])
        out = np.zeros((*ranges.shape, 5), np.float32)
        out[..., :3] = ranges[..., None] * dirs
        out[..., 3] = ranges
        out[..., 4] = 0.5
        return out

    dyn, sta = organised(True), organised(False)
    labels = np.zeros(dyn.shape[:3], np.int8)  # GROUND, but the occluder's pixels
    labels[(dyn[..., 3] > 0) & ((sta[..., 3] == 0) | (dyn[..., 3] < sta[..., 3] - 0.05))] = DYNAMIC
    return Sequence(name, dyn, sta, labels, poses, np.zeros((frames, 2, 2), np.float32))


def make_set(root: Path, name: str, splits: dict[str, list[str]], frames: int = 8) -> Path:
    """Write set `name` under `root` with the given splits, each sequence `frames` long."""
    folder = root / name
    names = sorted({s for seqs in splits.values() for s in seqs})
    for i, seq in enumerate(names):
        save_sequence(folder / f"{seq}.npz", make_sequence(seq, frames, start_x=2.0 * i))
    write_meta(folder, {"sensor": {"elevation_deg": list(PROJECTION.elevation_deg), "width": PROJECTION.width},
                        "grid": {"x_min": -1.0, "x_max": 1.0, "y_min": -1.0, "y_max": 1.0, "cell": 1.0},
                        "splits": splits, "frames": dict.fromkeys(names, frames)})
    return folder
