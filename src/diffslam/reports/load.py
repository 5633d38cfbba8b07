"""Reading the pipeline's other result files for the report notebooks: curves, poses, ablations (tables and
per-seed records: `diffslam.results.records`).

Reports read only these files (no training, no evaluation inside a notebook). Each reader checks the
columns or shape it relies on and raises `DataError` naming the file, so a report fails with a clear
message when a stage wrote something unexpected.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.errors import DataError
from diffslam.inputs import mark_input
from diffslam.results.records import read_csv


def load_curves(path: str | Path, required: tuple[str, ...] = ("epoch",)) -> pd.DataFrame:
    """A per-epoch training curve CSV (one row per epoch; columns as the trainer writes them)."""
    return read_csv(path, list(required))


def load_kitti_poses(path: str | Path) -> np.ndarray:
    """KITTI-format pose file (one row-major 3 x 4 matrix per line) -> (N, 4, 4) float64 homogeneous poses."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such pose file")
    mark_input(path)
    try:
        rows = np.loadtxt(path, dtype=np.float64, ndmin=2)
    except ValueError as err:
        raise DataError(f"{path}: not a KITTI pose file: {err}") from None
    if rows.shape[1] != 12 or rows.shape[0] == 0:
        raise DataError(f"{path}: expected N lines of 12 numbers, got shape {rows.shape}")
    if not np.isfinite(rows).all():
        raise DataError(f"{path}: holds NaN or inf")
    poses = np.tile(np.eye(4), (rows.shape[0], 1, 1))
    poses[:, :3, :4] = rows.reshape(-1, 3, 4)
    return poses


ABLATION_COLUMNS = ["factor", "key", "setting", "is_default", "seed", "metric", "value"]


def load_ablations(path: str | Path) -> pd.DataFrame:
    """Ablation results: one row per (factor, setting, seed, metric); `key` is the params key that was set."""
    frame = read_csv(path, ABLATION_COLUMNS)[ABLATION_COLUMNS]
    return frame.astype({"setting": str, "is_default": bool})

