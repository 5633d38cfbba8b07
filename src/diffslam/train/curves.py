"""Per-epoch training curves as CSV for DVC plots: one row per epoch.

Columns: epoch (1-based), slam (1 when the SLAM loss was on), windows (1 on the schedule's epochs, which
train on windows of contiguous frames in both variants), lr, seconds (wall time of the epoch), batches,
skipped (batches with a non-finite loss, not stepped), loss_total and loss_<term> for every term a task
reports (loss_model, loss_slam, and the task's parts of L_model); then, where present, val_metric (the
checkpoint rule's validation metric) and slam_grad_ratio / slam_grad_scale (|g_slam| / |g_model| and the
applied fraction of gamma, `diffslam.train.slam_gradient`). A value absent in an epoch (loss_slam in a
baseline epoch) is empty.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from diffslam.atomic import atomic_write

LEADING = ["epoch", "slam", "windows", "lr", "seconds", "batches", "skipped", "loss_total", "loss_model", "loss_slam"]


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
