"""Per-epoch training curves as CSV for DVC plots: one row per epoch.

Columns: epoch (1-based), slam (1 when the SLAM loss was on), windows (1 on the schedule's epochs, which
train on windows of contiguous frames in both variants), lr, batches,
skipped (batches with a non-finite loss, not stepped), loss_total and loss_<term> for every term a task
reports (loss_model, loss_slam, and the task's parts of L_model); then, where present, val_metric (the
checkpoint rule's validation metric) and slam_grad_ratio / slam_grad_scale (|g_slam| / |g_model| and the
applied fraction of gamma, `diffslam.train.slam_gradient`). A value absent in an epoch (loss_slam in a
baseline epoch) is empty.

The curves hold results only: the same inputs give the same bytes on every run (`diffslam verify` compares them
with the committed ones). Each epoch's wall time goes to a timings CSV of its own (columns epoch, seconds,
under metrics/timings/ in the pipeline), the one kind of output expected to differ between runs.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.errors import DataError

LEADING = ["epoch", "slam", "windows", "lr", "batches", "skipped", "loss_total", "loss_model", "loss_slam"]


def curves_frame(rows: list[dict]) -> pd.DataFrame:
    """Rows (dicts) -> a DataFrame with the fixed leading columns first, then the others sorted."""
    frame = pd.DataFrame(rows)
    for col in LEADING:
        if col not in frame:
            frame[col] = pd.NA
    rest = sorted(c for c in frame.columns if c not in LEADING)
    return frame[LEADING + rest]


def write_curves(rows: list[dict], path: str | Path) -> Path:
    """Write the curves so far, atomically."""
    frame = curves_frame(rows)
    return atomic_write(path, lambda tmp: frame.to_csv(tmp, index=False, float_format="%.6g"))


TIMING_COLUMNS = ["epoch", "seconds"]


def write_timings(rows: list[dict], path: str | Path) -> Path:
    """Write each epoch's wall time (rows of `TIMING_COLUMNS`) so far, atomically."""
    frame = pd.DataFrame(rows, columns=TIMING_COLUMNS)
    return atomic_write(path, lambda tmp: frame.to_csv(tmp, index=False, float_format="%.6g"))


def read_timings(path: str | Path, before: int) -> list[dict]:
    """The rows of a timings CSV for the epochs before `before` (those a resumed run keeps); none when the file
    is missing (a run interrupted before its first timing, or timings deleted), a `DataError` naming the file
    when it is not a timings CSV."""
    path = Path(path)
    if not path.is_file():
        return []
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: not a timings CSV ({type(err).__name__})") from None
    if list(frame.columns) != TIMING_COLUMNS:
        raise DataError(f"{path}: not a timings CSV (columns {list(frame.columns)}, expected {TIMING_COLUMNS})")
    kept = frame[frame["epoch"] < before]
    return [{"epoch": int(e), "seconds": float(s)} for e, s in zip(kept["epoch"], kept["seconds"], strict=True)]
