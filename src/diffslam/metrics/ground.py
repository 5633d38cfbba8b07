"""Ground segmentation and elevation metrics with GndNet's evaluation protocol.

A point is classified non-ground when its height is more than `threshold` (0.2 m) above the predicted
elevation of its grid cell, ground otherwise. Points that are unlabelled or off the grid are dropped.
Per frame: IoU, precision and recall of the ground class; the frames' scores are averaged (GndNet's "mIoU"
is that mean IoU). Elevation: mean squared error over the cells that hold ground-truth ground points.
Labels follow `diffslam.data.frame` (GROUND, STATIC, DYNAMIC, UNLABELLED).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from diffslam.data.frame import GROUND, UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.errors import DataError

NON_GROUND_THRESHOLD_M = 0.2
GNDNET_GRID = GridSpec()  # GndNet's 100 x 100 grid of 1 m cells over [-50, 50) m


@dataclass(frozen=True)
class GroundScores:
    """One frame's (or the frame-average of) ground-class scores and elevation MSE (m^2)."""

    iou: float
    precision: float
    recall: float
    mse: float


def _check(points: np.ndarray, labels: np.ndarray, elevation: np.ndarray, grid: GridSpec) -> None:
    if points.ndim != 2 or points.shape[1] < 3:
        raise DataError(f"points: expected (N, >=3), got shape {points.shape}")
    if labels.shape != (len(points),):
        raise DataError(f"labels: expected ({len(points)},), got shape {labels.shape}")
    if elevation.shape != grid.shape:
        raise DataError(f"elevation: expected grid shape {grid.shape}, got {elevation.shape}")


def classify_ground(points: np.ndarray, elevation: np.ndarray, grid: GridSpec,
                    threshold: float = NON_GROUND_THRESHOLD_M) -> tuple[np.ndarray, np.ndarray]:
    """(N, >=3) points (m) and an (nx, ny) elevation map -> (ground (N,) bool, on_grid (N,) bool)."""
    ix, iy, inside = grid.cell_index(points)
    cell_z = np.where(inside, elevation[ix.clip(0, grid.shape[0] - 1), iy.clip(0, grid.shape[1] - 1)], np.nan)
    return ~(points[:, 2] > cell_z + threshold) & inside, inside


def ground_cells(points: np.ndarray, is_ground: np.ndarray, grid: GridSpec) -> np.ndarray:
    """(nx, ny) bool: the cells holding at least one ground-truth ground point."""
    ix, iy, inside = grid.cell_index(points)
    mask = np.zeros(grid.shape, dtype=bool)
    keep = inside & is_ground
    mask[ix[keep], iy[keep]] = True
    return mask


def _ratio(num: int, den: int) -> float:
    """num / den, and 1.0 when den is 0 (nothing to find or nothing claimed: no error made)."""
    return float(num) / den if den else 1.0


def frame_scores(points: np.ndarray, labels: np.ndarray, pred_elevation: np.ndarray, true_elevation: np.ndarray,
                 grid: GridSpec = GNDNET_GRID, threshold: float = NON_GROUND_THRESHOLD_M) -> GroundScores:
    """Scores of one frame: points (N, >=3) m, labels (N,), predicted and true (nx, ny) elevation maps (m)."""
    points, labels = np.asarray(points), np.asarray(labels)
    pred_elevation, true_elevation = np.asarray(pred_elevation), np.asarray(true_elevation)
    _check(points, labels, pred_elevation, grid)
    if true_elevation.shape != grid.shape:
        raise DataError(f"true elevation: expected grid shape {grid.shape}, got {true_elevation.shape}")
    pred_ground, inside = classify_ground(points, pred_elevation, grid, threshold)
    keep = inside & (labels != UNLABELLED)
    truth = labels[keep] == GROUND
    pred = pred_ground[keep]
    tp = int((pred & truth).sum())
    fp = int((pred & ~truth).sum())
    fn = int((~pred & truth).sum())
    cells = ground_cells(points, labels == GROUND, grid) & np.isfinite(true_elevation)
    mse = float(((pred_elevation[cells] - true_elevation[cells]) ** 2).mean()) if cells.any() else float("nan")
    return GroundScores(iou=_ratio(tp, tp + fp + fn), precision=_ratio(tp, tp + fp), recall=_ratio(tp, tp + fn),
                        mse=mse)


def mean_scores(frames: list[GroundScores]) -> GroundScores:
    """The average over frames (frames without ground cells are left out of the MSE mean)."""
    if not frames:
        raise DataError("no frames to average")
    table = {k: np.array([asdict(f)[k] for f in frames], dtype=np.float64) for k in asdict(frames[0])}
    return GroundScores(**{k: float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
                           for k, v in table.items()})
