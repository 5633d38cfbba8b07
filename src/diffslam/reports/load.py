"""Reading the pipeline's result files for the report notebooks: tables, per-seed records, curves, poses.

Reports read only these files (no training, no evaluation inside a notebook). Each reader checks the
columns or shape it relies on and raises `DataError` naming the file, so a report fails with a clear
message when a stage wrote something unexpected.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.errors import DataError
from diffslam.reports.tables import COLUMNS, RECORD_COLUMNS

RECORDS_DIR = Path("metrics/records")


def _read_csv(path: str | Path, required: list[str]) -> pd.DataFrame:
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file (has its pipeline stage run?)")
    try:
        frame = pd.read_csv(path, dtype={"run": str, "dataset": str, "table": str, "metric": str, "variant": str})
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: not a readable CSV file: {err}") from None
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise DataError(f"{path}: missing columns {missing}")
    if frame.empty:
        raise DataError(f"{path}: holds no rows")
    return frame


def load_table(path: str | Path) -> pd.DataFrame:
    """A long-form table (`table, dataset, run, metric, variant, mean, std, n_seeds, paper`)."""
    return _read_csv(path, COLUMNS)[COLUMNS]


def records_path(table_path: str | Path, records_dir: str | Path = RECORDS_DIR) -> Path:
    """The per-seed records file that stands beside a table: `metrics/records/<table file stem>.csv`."""
    return Path(records_dir) / f"{Path(table_path).stem}.csv"


def load_records(path: str | Path) -> pd.DataFrame:
    """Per-seed records (`table, dataset, run, metric, variant, seed, value`); value must be finite."""
    frame = _read_csv(path, RECORD_COLUMNS)[RECORD_COLUMNS]
    values = pd.to_numeric(frame["value"], errors="coerce")
    if not np.isfinite(values).all():
        raise DataError(f"{path}: column 'value' holds NaN, inf or non-numbers")
    return frame.assign(value=values)


def load_curves(path: str | Path, required: tuple[str, ...] = ("epoch",)) -> pd.DataFrame:
    """A per-epoch training curve CSV (one row per epoch; columns as the trainer writes them)."""
    return _read_csv(path, list(required))


def load_kitti_poses(path: str | Path) -> np.ndarray:
    """KITTI-format pose file (one row-major 3 x 4 matrix per line) -> (N, 4, 4) float64 homogeneous poses."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such pose file")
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
    frame = _read_csv(path, ABLATION_COLUMNS)[ABLATION_COLUMNS]
    return frame.astype({"setting": str, "is_default": bool})


def with_references(records: pd.DataFrame, references_path: str | Path | None) -> pd.DataFrame:
    """`records` with the reference predictors' records of `references_path` (a records CSV, e.g.
    metrics/references/ae.csv) appended; unchanged for None."""
    if references_path is None:
        return records
    return pd.concat([records, load_records(references_path)], ignore_index=True)
