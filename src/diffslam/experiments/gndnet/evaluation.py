"""GndNet's evaluation protocol on test frames, with `diffslam.metrics.ground` (MSE, ground IoU/precision/recall).

Per frame (`diffslam.metrics.ground.frame_scores`): MSE of the predicted elevation over the cells that hold
true ground points (m^2); a point on the grid is predicted ground when z <= h_pred(cell) + tau (GndNet's
tau = 0.2 m), true ground when labelled GROUND (UNLABELLED points are left out); IoU, precision and recall of
the ground class. Each metric is then averaged over the frames where it is defined ("mIoU" is that mean IoU,
as GndNet reports it). Frames without per-point labels (GndNet's processed format) score NaN.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import torch

from diffslam.data.grid import GridSpec
from diffslam.experiments.gndnet.frames import GroundFrame
from diffslam.metrics.ground import frame_scores

METRICS = ("mse", "miou", "precision", "recall")


def frame_metrics(pred: torch.Tensor, frame: GroundFrame, grid: GridSpec, tau: float) -> dict[str, float]:
    """Metrics of one frame with predicted elevation `pred` (nx, ny) on `grid`; NaN without labels."""
    if frame.labels is None:
        return dict.fromkeys(METRICS, math.nan)
    scores = frame_scores(frame.points[:, :3].cpu().numpy(), frame.labels.cpu().numpy(), pred.cpu().numpy(),
                          frame.elevation.cpu().numpy(), grid, tau)
    return {"mse": scores.mse, "miou": scores.iou, "precision": scores.precision, "recall": scores.recall}


@torch.no_grad()
def evaluate_frames(predict, frames: list[GroundFrame], grid: GridSpec, tau: float,
                    batch_size: int = 8) -> pd.DataFrame:
    """One row per frame (source + METRICS); `predict(frames) -> (B, nx, ny)` is the model in eval mode."""
    rows = []
    for k in range(0, len(frames), batch_size):
        chunk = frames[k:k + batch_size]
        for frame, pred in zip(chunk, predict(chunk), strict=True):
            rows.append({"source": frame.source, **frame_metrics(pred, frame, grid, tau)})
    return pd.DataFrame(rows, columns=["source", *METRICS])


def summarise(per_frame: pd.DataFrame) -> dict[str, float]:
    """Means over frames of each metric (NaN frames left out) and the number of frames evaluated."""
    out = {m: float(np.nanmean(per_frame[m])) if per_frame[m].notna().any() else math.nan for m in METRICS}
    out["frames"] = len(per_frame)
    return out
