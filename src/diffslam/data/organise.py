"""Organising an unordered point cloud into a spinning LiDAR's range image (numpy, not differentiable).

Each point goes to the pixel of its azimuth column and nearest beam row (the convention of
`diffslam.data.projection`); where several points share a pixel the nearest one wins. Points outside the
beams' vertical field of view (by more than one beam spacing) or at range 0 are dropped.
"""

from __future__ import annotations

import numpy as np

from diffslam.data.frame import UNLABELLED
from diffslam.data.projection import SphericalProjection


def pixel_indices(xyz: np.ndarray, projection: SphericalProjection) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row, col, range) of points (N, 3) in the sensor frame; row -1 where outside the beams."""
    rng = np.linalg.norm(xyz, axis=1)
    az = np.arctan2(xyz[:, 1], xyz[:, 0])
    col = np.clip(np.floor((1.0 - az / np.pi) * 0.5 * projection.width).astype(np.int64), 0, projection.width - 1)
    el = np.arcsin(np.clip(xyz[:, 2] / np.maximum(rng, 1e-9), -1, 1))
    beams = np.deg2rad(np.asarray(projection.elevation_deg))
    order = np.argsort(beams)
    pos = np.clip(np.searchsorted(beams[order], el), 1, len(beams) - 1) if len(beams) > 1 else np.zeros(len(el), int)
    if len(beams) > 1:
        lower, upper = order[pos - 1], order[pos]
        row = np.where(np.abs(el - beams[lower]) <= np.abs(el - beams[upper]), lower, upper)
        spacing = np.abs(np.diff(beams)).max()
    else:
        row, spacing = np.zeros(len(el), np.int64), np.deg2rad(0.1)
    outside = (el > beams.max() + spacing) | (el < beams.min() - spacing) | (rng <= 0)
    return np.where(outside, -1, row), col, rng


def to_range_image(points: np.ndarray, projection: SphericalProjection,
                   labels: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(image (H, W, 5) float32 x, y, z, range, intensity, label image (H, W) int8) of points (N, 4).

    Pixels without a point are zero in the image and UNLABELLED in the label image; `labels` (N,) int8
    default to UNLABELLED."""
    h, w = projection.height, projection.width
    row, col, rng = pixel_indices(points[:, :3].astype(np.float64), projection)
    keep = np.flatnonzero(row >= 0)
    # far points first, so that the nearest point of each pixel is written last and wins
    keep = keep[np.argsort(-rng[keep], kind="stable")]
    pix = row[keep] * w + col[keep]
    image = np.zeros((h * w, 5), np.float32)
    image[pix, :3] = points[keep, :3]
    image[pix, 3] = rng[keep]
    image[pix, 4] = points[keep, 3]
    label_image = np.full(h * w, UNLABELLED, np.int8)
    if labels is not None:
        label_image[pix] = labels[keep]
    return image.reshape(h, w, 5), label_image.reshape(h, w)
