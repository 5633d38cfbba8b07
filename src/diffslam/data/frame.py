"""The in-memory LiDAR frame that every data source (the simulator and the real-format loaders) yields."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GROUND, STATIC, DYNAMIC, UNLABELLED = 0, 1, 2, -1
"""Per-point label values: ground, static non-ground, dynamic actor, unknown."""


@dataclass
class LidarFrame:
    """One LiDAR scan with whatever annotation its source has (absent fields are None).

    points:        (N, 4) float32: x, y, z in metres in the sensor frame, intensity in [0, 1].
    labels:        (N,) int8 per point: GROUND, STATIC, DYNAMIC or UNLABELLED.
    pose:          (4, 4) float64 sensor-to-world transform (ground truth), or None.
    range_image:   (H, W, 5) float32 organised scan: x, y, z, range (m, 0 where no return), intensity.
    static_range_image: (H, W, 5) float32 the same pose's scan of the static scene (paired data), or None.
    label_image:   (H, W) int8 labels of `range_image` pixels, or None.
    elevation:     (nx, ny) float32 true terrain height per grid cell, metres in the sensor frame
                   (cell [i, j] covers x in [x_min + i*cell, ...), y in [y_min + j*cell, ...)); NaN where unknown.
    source:        where the frame came from (file path or "set/sequence/index"), for error messages.
    """

    points: np.ndarray
    labels: np.ndarray | None = None
    pose: np.ndarray | None = None
    range_image: np.ndarray | None = None
    static_range_image: np.ndarray | None = None
    label_image: np.ndarray | None = None
    elevation: np.ndarray | None = None
    source: str = ""
