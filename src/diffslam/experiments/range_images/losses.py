"""Losses and metrics shared by AE_lidar and DSLR on polar range images.

- `reconstruction_loss`: L1 (Caccia's and DSLR's reconstruction loss) or L2 between polar images.
- `range_slam_loss`: the SLAM branch. Decoded (B, T, 2, h, w) polar images -> metric xyz through the layout
  (differentiable) -> `diffslam.slam.slam_loss` against the target windows, with projective association on
  the (strided) range grid. Pixels whose target is empty (a row without any return) are weighted 0. The
  reference trajectories (`reference_trajectories`) depend only on the targets and can be cached.
- `chamfer_per_scan`: DSLR's Chamfer distance (sum of squared nearest-neighbour distances in both directions)
  between predicted and target scans, in the dataset's normalised coordinates, over pixels whose target holds
  a return (and, on the predicted side, that the model did not drop).
"""

from __future__ import annotations

import numpy as np
import torch

from diffslam.config.slam import SlamParams
from diffslam.data.projection import SphericalProjection, polar_to_xyz
from diffslam.experiments.range_images.preprocess import RangeLayout
from diffslam.metrics.chamfer import chamfer_distance, chamfer_split
from diffslam.slam import odometry, slam_loss

RECONSTRUCTION_LOSSES = ("l1", "l2")


def reconstruction_loss(pred: torch.Tensor, target: torch.Tensor, kind: str = "l1") -> torch.Tensor:
    """Error between (B, 2, h, w) polar images (normalised units): "l1" the mean absolute error (the papers'),
    "l2" the mean squared error. The Chamfer metric sums squared distances, so a few returns far off (e.g. a
    distant building seen through a gap, 30 m from its neighbours) dominate it; L1's gradient does not grow
    with the error and lets the decoder smooth them away, L2's does."""
    error = pred - target
    if kind == "l1":
        return error.abs().mean()
    if kind == "l2":
        return (error * error).mean()
    raise ValueError(f"reconstruction_loss: unknown kind {kind!r} (l1, l2)")


def strided_layout(layout: RangeLayout, stride: int) -> RangeLayout:
    """The layout of every `stride`-th row and column (fewer points for a cheaper SLAM loss)."""
    proj = layout.projection
    reduced = SphericalProjection(proj.elevation_deg[::stride], -(-proj.width // stride))
    return RangeLayout(reduced, layout.azimuths[::stride], layout.scale_m)


def _slam_scans(images: torch.Tensor, layout: RangeLayout, stride: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, T, 2, h, w) polar windows -> strided metric points (B, T, h', w', 3) and their beam model."""
    small = strided_layout(layout, stride)
    return small.to_xyz(images[..., ::stride, ::stride]), small.projection


def reference_trajectories(target: torch.Tensor, layout: RangeLayout, slam: SlamParams,
                           pixel_stride: int) -> torch.Tensor:
    """(B, T, 4, 4) odometry on the target windows (no gradient): `range_slam_loss`'s reference, which
    depends only on the targets, so callers may compute it once and pass it again. `slam`: the SLAM
    branch's resolved parameters (`branch_slam_params`)."""
    s = pixel_stride
    xyz, projection = _slam_scans(target, layout, s)
    weights = (target[:, :, 0, ::s, ::s] > 0).to(target.dtype)
    with torch.no_grad():
        return odometry(xyz, weights, config=slam.icp, projection=projection)


def range_slam_loss(pred: torch.Tensor, target: torch.Tensor, layout: RangeLayout, slam: SlamParams,
                    pixel_stride: int, reference: torch.Tensor | None = None) -> torch.Tensor:
    """L_slam of (B, T, 2, h, w) predicted windows against target windows (normalised polar images) at every
    `pixel_stride`-th row and column; `slam`: the branch's resolved parameters (`branch_slam_params`);
    `reference`: the targets' (B, T, 4, 4) `reference_trajectories` if already known."""
    s = pixel_stride
    pred_xyz, projection = _slam_scans(pred, layout, s)
    target_xyz, _ = _slam_scans(target, layout, s)
    weights = (target[:, :, 0, ::s, ::s] > 0).to(pred.dtype)
    return slam_loss(pred_xyz, target_xyz, weights, weights, config=slam, projection=projection,
                     reference=reference)


def normalised_xyz(polar: torch.Tensor, layout: RangeLayout) -> torch.Tensor:
    """(N, 2, h, w) normalised polar images -> (N, h, w, 3) points in normalised units (metres / scale)."""
    az = torch.tensor(layout.azimuths, dtype=polar.dtype, device=polar.device)
    return polar_to_xyz(polar, az)


@torch.no_grad()
def chamfer_per_scan(pred: torch.Tensor, target: torch.Tensor, layout: RangeLayout) -> np.ndarray:
    """(N,) DSLR Chamfer distances between (N, 2, h, w) predicted and target polar images. A predicted pixel
    is a point where its target holds a return and it is not exactly 0 (a model that drops a pixel, e.g. by a
    validity head, sets it to 0: no return, as the preprocessing writes one)."""
    pred_xyz, target_xyz, returns, keep = _scan_clouds(pred, target, layout)
    return chamfer_distance(pred_xyz, target_xyz, variant="dslr", a_mask=returns, b_mask=keep).cpu().numpy()


def _scan_clouds(pred: torch.Tensor, target: torch.Tensor, layout: RangeLayout):
    """(pred points (N, h*w, 3), target points (N, h*w, 3), pred's returns (N, h*w), target's returns (N, h*w))
    of the Chamfer protocol of `chamfer_per_scan`."""
    pred_xyz = normalised_xyz(pred, layout).flatten(1, 2)
    target_xyz = normalised_xyz(target, layout).flatten(1, 2)
    keep = target[:, 0].flatten(1) > 0
    returns = keep & (pred[:, 0].flatten(1) != 0)
    return pred_xyz, target_xyz, returns, keep


@torch.no_grad()
def chamfer_split_per_scan(pred: torch.Tensor, target: torch.Tensor, layout: RangeLayout,
                           region: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """((N,) dynamic part, (N,) static part) of `chamfer_per_scan`: the terms of the points in the pixels of
    `region` (N, h, w) bool (where the dynamic and the static scan differ) and those of all other pixels; they
    add up to `chamfer_per_scan`."""
    pred_xyz, target_xyz, returns, keep = _scan_clouds(pred, target, layout)
    flat = region.flatten(1).to(pred_xyz.device)
    inside, outside = chamfer_split(pred_xyz, target_xyz, flat, flat, "dslr", a_mask=returns, b_mask=keep)
    return inside.cpu().numpy(), outside.cpu().numpy()
