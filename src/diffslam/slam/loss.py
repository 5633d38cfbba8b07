"""The SLAM loss: trajectory error between odometry on the model's scans and on the target scans.

The reference trajectory is computed from the target scans without gradient (self-supervised: no dataset
poses); the predicted one from the model's scans, differentiably through ICP to the points and weights.
"""

from __future__ import annotations

import torch

from diffslam.config.slam import SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.slam import se3
from diffslam.slam.odometry import odometry
from diffslam.train.precision import float32


def waypoint_error(pred: torch.Tensor, ref: torch.Tensor, rotation_weight: float) -> torch.Tensor:
    """Eq. 3 per window: (B, T, 4, 4) poses from a common start -> (B,) mean over way-points of
    ||t_pred - t_ref||^2 (m^2) + rotation_weight * angle(R_pred^T R_ref)^2 (rad^2)."""
    dt = ((pred[..., :3, 3] - ref[..., :3, 3]) ** 2).sum(-1)
    dr = se3.rotation_angle_sq(pred[..., :3, :3].transpose(-1, -2) @ ref[..., :3, :3])
    return (dt + rotation_weight * dr).mean(-1)


def relative_se2(poses: torch.Tensor) -> torch.Tensor:
    """(B, T, 4, 4) poses -> (B, T-1, 3) per-step relative motion reduced to SE(2): x, y (m), yaw (rad)."""
    rel = se3.inverse(poses[:, :-1]) @ poses[:, 1:]
    yaw = torch.atan2(rel[..., 1, 0], rel[..., 0, 0])
    return torch.stack((rel[..., 0, 3], rel[..., 1, 3], yaw), dim=-1)


def relative_se2_error(pred: torch.Tensor, ref: torch.Tensor, rotation_weight: float) -> torch.Tensor:
    """The authors' loss per window: (B,) mean squared difference of the per-step (x, y, yaw), the yaw
    term weighted by rotation_weight."""
    d = relative_se2(pred) - relative_se2(ref)
    scale = torch.tensor([1.0, 1.0, rotation_weight], dtype=d.dtype, device=d.device)
    return (d * d * scale).mean(dim=(-1, -2))


@float32  # under mixed precision the odometry and the poses stay float32
def slam_loss(
    pred_scans: torch.Tensor,
    target_scans: torch.Tensor,
    pred_weights: torch.Tensor | None = None,
    target_weights: torch.Tensor | None = None,
    *,
    config: SlamParams | None = None,
    projection: SphericalProjection | None = None,
    reference: torch.Tensor | None = None,
) -> torch.Tensor:
    """Scalar SLAM loss, the mean over B windows of T contiguous scans.

    pred_scans, target_scans: (B, T, N, 3) clouds or (B, T, H, W, 3) organised points (metres, each scan in
    its sensor frame; zeros where there is no return). *_weights: matching (B, T, N) / (B, T, H, W) in
    [0, 1]; gradient flows to `pred_scans` and `pred_weights`. Mode `config.loss.mode`: `waypoint` (eq. 3)
    or `relative_se2` (the authors' code). Zero when the prediction equals the target.
    reference: optional (B, T, 4, 4) `odometry(target_scans, target_weights)` computed before; it does not
    depend on the model, so a trainer may cache it per window instead of recomputing it every epoch.
    """
    config = config or SlamParams()
    if pred_scans.shape != target_scans.shape:
        raise DataError(f"pred_scans {tuple(pred_scans.shape)} and target_scans {tuple(target_scans.shape)} "
                        "differ in shape")
    if pred_scans.shape[1] < 2:
        raise DataError(f"a window needs at least 2 scans, got T = {pred_scans.shape[1]}")
    if reference is not None:
        if reference.shape != (*pred_scans.shape[:2], 4, 4):
            raise DataError(f"reference: expected poses of shape {(*pred_scans.shape[:2], 4, 4)}, "
                            f"got {tuple(reference.shape)}")
        ref = reference.detach().to(pred_scans.dtype)
    else:
        with torch.no_grad():
            ref = odometry(target_scans.detach(), None if target_weights is None else target_weights.detach(),
                           config=config.icp, projection=projection)
    pred = odometry(pred_scans, pred_weights, config=config.icp, projection=projection)
    if config.loss.mode == "waypoint":
        per_window = waypoint_error(pred, ref, config.loss.rotation_weight)
    else:
        per_window = relative_se2_error(pred, ref, config.loss.rotation_weight)
    return per_window.mean()
