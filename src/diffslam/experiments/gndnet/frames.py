"""GndNet's training and test frames: scans with their pillar encoding, labels and elevation on the model's grid.

A `GroundFrame` keeps the scan's points in their original order (an organised range image flattened row by
row, so the SLAM branch can hand them back to the odometry as (H, W) images), each point's grid cell, and
the pillar features that the model's input needs (computed once, not every epoch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from diffslam.data.grid import GridSpec
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.gndnet.config import GndNetGridParams
from diffslam.models.pillars import PillarInput, pillar_features, point_cells


@dataclass
class GroundFrame:
    """One scan prepared for GndNet.

    points:      (N, 4) float32 x, y, z (metres, sensor frame), intensity; rows of zeros where no return.
    cells:       (N,) int64 flat cell `ix * ny + iy` of each point on the model's grid, -1 off the grid/band
                 or without a return.
    labels:      (N,) int8 GROUND/STATIC/DYNAMIC/UNLABELLED, or None.
    elevation:   (nx, ny) float32 true terrain height per cell (metres, sensor frame), NaN where unknown.
    image_shape: (H, W) when `points` is a flattened range image, else None.
    features, feature_cells: (M, 9) pillar features and (M,) cells of the points with cells >= 0.
    source:      "sequence/index", for messages and the metrics JSON.
    """

    points: torch.Tensor
    cells: torch.Tensor
    labels: torch.Tensor | None
    elevation: torch.Tensor
    image_shape: tuple[int, int] | None
    features: torch.Tensor
    feature_cells: torch.Tensor
    source: str


def model_grid(grid: GndNetGridParams) -> GridSpec:
    """The `GridSpec` of the gndnet grid params."""
    return GridSpec(grid.x_min, grid.x_max, grid.y_min, grid.y_max, grid.cell)


def crop_elevation(elevation: np.ndarray, source: GridSpec, target: GridSpec) -> np.ndarray:
    """(..., nx, ny) elevation on `source` -> on `target`, which must be a cell-aligned part of `source`
    with the same cell size (e.g. the model's 40 m x 40 m out of the data's 100 m x 100 m)."""
    if abs(source.cell - target.cell) > 1e-9:
        raise ParamsError(f"gndnet.grid.cell {target.cell} differs from the data's grid cell {source.cell}")
    ox, oy = (target.x_min - source.x_min) / source.cell, (target.y_min - source.y_min) / source.cell
    (nx, ny), (sx, sy) = target.shape, source.shape
    ix, iy = round(ox), round(oy)
    if abs(ox - ix) > 1e-6 or abs(oy - iy) > 1e-6 or ix < 0 or iy < 0 or ix + nx > sx or iy + ny > sy:
        raise ParamsError(f"gndnet.grid {target} is not a cell-aligned part of the data's grid {source}")
    if elevation.shape[-2:] != (sx, sy):
        raise DataError(f"elevation of shape {elevation.shape} does not match the data grid {source.shape}")
    return elevation[..., ix:ix + nx, iy:iy + ny]


def make_frame(points: np.ndarray, labels: np.ndarray | None, elevation: np.ndarray, grid: GndNetGridParams,
               image_shape: tuple[int, int] | None, source: str,
               device: torch.device | str | None = None) -> GroundFrame:
    """A `GroundFrame` from numpy arrays: points (N, 4), labels (N,) or None, elevation on the model's grid;
    its tensors on `device` (None: where torch puts numpy arrays)."""
    if points.ndim != 2 or points.shape[1] < 4 or not np.isfinite(points[:, :4]).all():
        raise DataError(f"{source}: points must be finite (N, 4) arrays, got shape {points.shape}")
    spec = model_grid(grid)
    if elevation.shape != spec.shape:
        raise DataError(f"{source}: elevation of shape {elevation.shape}, the gndnet grid is {spec.shape}")
    pts = torch.as_tensor(np.ascontiguousarray(points[:, :4], dtype=np.float32))
    cells = point_cells(pts, spec, grid.z_min, grid.z_max)
    cells = torch.where(pts[:, :3].abs().sum(-1) > 0, cells, torch.full_like(cells, -1))
    keep = cells >= 0
    if not keep.any():
        raise DataError(f"{source}: no point of the scan falls on the gndnet grid {spec}")
    def on(x: torch.Tensor) -> torch.Tensor:
        return x if device is None else x.to(device)

    lab = None if labels is None else on(torch.as_tensor(np.asarray(labels, dtype=np.int8).reshape(-1)))
    features = pillar_features(pts[keep], cells[keep], spec)
    return GroundFrame(on(pts), on(cells), lab, on(torch.as_tensor(elevation, dtype=torch.float32)), image_shape,
                       on(features), on(cells[keep]), source)


def frames_from_sequence(sequence, data_grid: GridSpec, grid: GndNetGridParams, step: int,
                         device: torch.device | str | None = None) -> list[GroundFrame]:
    """Every `step`-th frame of a benchmark `Sequence` (dynamic (T, H, W, 5), labels (T, H, W),
    elevation (T, nx, ny) on `data_grid`) as `GroundFrame`s, in time order."""
    elevation = crop_elevation(sequence.elevation, data_grid, model_grid(grid))
    frames = []
    for t in range(0, sequence.dynamic.shape[0], step):
        image = sequence.dynamic[t]
        h, w = image.shape[:2]
        points = image[..., [0, 1, 2, 4]].reshape(-1, 4)
        frames.append(make_frame(points, sequence.labels[t].reshape(-1), elevation[t], grid, (h, w),
                                 f"{sequence.name}/{t}", device))
    return frames


def pillar_batch(frames: list[GroundFrame], grid: GndNetGridParams) -> PillarInput:
    """The model input of a batch of frames (their precomputed pillar features, cells offset per scan)."""
    nx, ny = model_grid(grid).shape
    cells = [f.feature_cells + b * nx * ny for b, f in enumerate(frames)]
    return PillarInput(torch.cat([f.features for f in frames]), torch.cat(cells), len(frames), (nx, ny))
