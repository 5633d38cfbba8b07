"""Ground-truth elevation grids from labelled ground points, for real data without a simulator's terrain.

An approximation of GndNet's (unpublished) surface fit: the mean ground-point height per cell, holes filled
from the nearest observed cells, then a box filter. Cells farther than `max_fill` cells from any observed
one stay NaN (unknown).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from diffslam.data.grid import GridSpec


def ground_elevation(points: np.ndarray, ground: np.ndarray, grid: GridSpec, smooth: int = 3,
                     max_fill: float = 5.0) -> np.ndarray:
    """(nx, ny) float32 elevation (metres, the points' frame) from points (N, >= 3) and a ground mask (N,)."""
    ix, iy, inside = grid.cell_index(points[:, :2])
    sel = inside & ground
    nx, ny = grid.shape
    total = np.zeros(nx * ny)
    count = np.zeros(nx * ny)
    np.add.at(total, ix[sel] * ny + iy[sel], points[sel, 2])
    np.add.at(count, ix[sel] * ny + iy[sel], 1)
    observed = (count > 0).reshape(nx, ny)
    if not observed.any():
        return np.full((nx, ny), np.nan, np.float32)
    mean = (total / np.maximum(count, 1)).reshape(nx, ny)
    dist, (ni, nj) = ndimage.distance_transform_edt(~observed, return_indices=True)
    filled = mean[ni, nj]
    smoothed = ndimage.uniform_filter(filled, size=smooth, mode="nearest") if smooth > 1 else filled
    return np.where(dist <= max_fill, smoothed, np.nan).astype(np.float32)
