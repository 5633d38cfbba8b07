"""Tiny ray-cast scenes for the GndNet tests: a sloped ground, two side walls and a front wall.

`tiny_sequence` mimics the benchmark's `Sequence` (dynamic (T, H, W, 5), labels (T, H, W), elevation
(T, nx, ny) in the sensor frame) for a sensor driving along +x, so the tests need no prepared data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from diffslam.data.frame import GROUND, STATIC, UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.data.projection import SphericalProjection

SLOPE, HEIGHT, WALL_Y, FRONT_X, MAX_RANGE = 0.05, 1.7, 7.0, 24.0, 30.0
PROJECTION = SphericalProjection.uniform(12, 2.0, -24.0, 48)
GRID = GridSpec(-12.0, 12.0, -12.0, 12.0, 1.0)


@dataclass
class TinySequence:
    name: str
    dynamic: np.ndarray
    labels: np.ndarray
    elevation: np.ndarray
    poses: np.ndarray


def _ground_z(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return -HEIGHT + SLOPE * x + 0.3 * np.sin(0.4 * y)


def tiny_sequence(name: str = "00", frames: int = 6, step_m: float = 0.4, seed: int = 0) -> TinySequence:
    """Ray-cast `frames` scans (12 x 48) of a sensor at x = t * step_m; Gaussian range noise from `seed`."""
    rng = np.random.default_rng(seed)
    dirs = PROJECTION.ray_directions(torch.zeros(1, dtype=torch.float64)).numpy()
    xc, yc = GRID.centres()
    images, labels, elevations, poses = [], [], [], []
    for t in range(frames):
        ox = t * step_m
        s = np.linspace(0.5, MAX_RANGE, 600)[:, None, None]
        px, py, pz = ox + s * dirs[..., 0], s * dirs[..., 1], s * dirs[..., 2]
        hit_ground = pz <= _ground_z(px, py)
        hit_wall = (np.abs(py) >= WALL_Y) | (px >= FRONT_X)
        hit = hit_ground | hit_wall
        first = np.where(hit.any(0), hit.argmax(0), -1)
        rng_m = np.where(first >= 0, s[np.maximum(first, 0), 0, 0], 0.0) + rng.normal(0, 0.01, first.shape)
        rng_m = np.where(first >= 0, rng_m, 0.0)
        ground = np.take_along_axis(hit_ground, np.maximum(first, 0)[None], 0)[0] & (first >= 0)
        xyz = rng_m[..., None] * dirs
        image = np.concatenate((xyz, rng_m[..., None], np.full_like(rng_m[..., None], 0.5)), -1)
        images.append(image.astype(np.float32))
        labels.append(np.where(first < 0, UNLABELLED, np.where(ground, GROUND, STATIC)).astype(np.int8))
        elevations.append(_ground_z(ox + xc[:, None], yc[None, :] + 0 * xc[:, None]).astype(np.float32))
        pose = np.eye(4)
        pose[0, 3] = ox
        poses.append(pose)
    return TinySequence(name, np.stack(images), np.stack(labels), np.stack(elevations), np.stack(poses))
