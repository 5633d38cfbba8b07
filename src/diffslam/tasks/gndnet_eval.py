"""GndNet's evaluation protocol on test frames: elevation MSE and ground-class IoU, precision, recall.

Per frame: MSE of the predicted elevation over the cells that hold true ground points (m^2); a point on
the grid is predicted ground when z <= h_pred(cell) + tau (GndNet's tau = 0.2 m) and is ground when
labelled GROUND (points without a label, UNLABELLED, are left out); IoU = TP / (TP + FP + FN), precision =
TP / (TP + FP), recall = TP / (TP + FN) of the ground class. Each metric is then averaged over the
frames where it is defined ("mIoU" is that mean IoU, as GndNet reports it).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import torch

from diffslam.data.frame import GROUND, UNLABELLED
from diffslam.tasks.ground_frames import GroundFrame

METRICS = ("mse", "miou", "precision", "recall")


def _ratio(num: float, den: float) -> float:
    return num / den if den > 0 else math.nan


def frame_metrics(pred: torch.Tensor, frame: GroundFrame, tau: float) -> dict[str, float]:
    """Metrics of one frame with predicted elevation `pred` (nx, ny); NaN where a metric is undefined
    (segmentation metrics without labels, MSE without true ground cells)."""
    on_grid = frame.cells >= 0
    z = frame.points[:, 2]
    flat_pred, flat_true = pred.flatten(), frame.elevation.flatten()
    if frame.labels is None:
        return {"mse": math.nan, "miou": math.nan, "precision": math.nan, "recall": math.nan}
    labelled = on_grid & (frame.labels != UNLABELLED)
    truth = frame.labels[labelled] == GROUND
    ground_cells = torch.unique(frame.cells[labelled][truth])
    known = ground_cells[torch.isfinite(flat_true[ground_cells])]
    mse = float(((flat_pred[known] - flat_true[known]) ** 2).mean()) if len(known) else math.nan
    predicted = z[labelled] <= flat_pred[frame.cells[labelled]] + tau
    tp = float((predicted & truth).sum())
    fp = float((predicted & ~truth).sum())
    fn = float((~predicted & truth).sum())
    return {"mse": mse, "miou": _ratio(tp, tp + fp + fn), "precision": _ratio(tp, tp + fp),
            "recall": _ratio(tp, tp + fn)}


@torch.no_grad()
def evaluate_frames(predict, frames: list[GroundFrame], tau: float, batch_size: int = 8) -> pd.DataFrame:
    """One row per frame (source + METRICS); `predict(frames) -> (B, nx, ny)` is the model in eval mode."""
    rows = []
    for k in range(0, len(frames), batch_size):
        chunk = frames[k:k + batch_size]
        for frame, pred in zip(chunk, predict(chunk), strict=True):
            rows.append({"source": frame.source, **frame_metrics(pred, frame, tau)})
    return pd.DataFrame(rows, columns=["source", *METRICS])


def summarise(per_frame: pd.DataFrame) -> dict[str, float]:
    """Means over frames of each metric (NaN frames left out) and the number of frames evaluated."""
    out = {m: float(np.nanmean(per_frame[m])) if per_frame[m].notna().any() else math.nan for m in METRICS}
    out["frames"] = len(per_frame)
    return out
