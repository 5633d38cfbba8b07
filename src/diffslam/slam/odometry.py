"""LiDAR odometry over windows of contiguous scans: each scan registered to the previous one, poses chained."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import torch

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.slam import se3
from diffslam.slam.icp import icp, resolve_icp_params


def odometry(
    scans: torch.Tensor,
    weights: torch.Tensor | None = None,
    *,
    config: IcpParams | None = None,
    projection: SphericalProjection | None = None,
) -> torch.Tensor:
    """Trajectories of B windows of T scans.

    scans: (B, T, N, 3) clouds or (B, T, H, W, 3) organised range-image points, each in its own sensor frame
    (metres); weights: (B, T, N) / (B, T, H, W) in [0, 1] or None. Scan t is registered to scan t-1.
    `icp.pairs` "sequential": from the constant-velocity guess (the previous relative motion; identity for
    the first pair), the pairs of all windows at step t solved as one batch; "batched": all B (T-1) pairs
    in one ICP call from the identity (`batched_steps`).
    Returns (B, T, 4, 4) poses of every scan in the first scan's frame (pose 0 is the identity).
    """
    if scans.ndim not in (4, 5) or scans.shape[-1] != 3:
        raise DataError(f"scans: expected (B, T, N, 3) or (B, T, H, W, 3), got shape {tuple(scans.shape)}")
    B, T = scans.shape[:2]
    if resolve_icp_params(config).pairs == "batched":
        return chain(batched_steps(scans, weights, config=config, projection=projection))
    pose = se3.identity(B, dtype=scans.dtype, device=scans.device)
    poses = [pose]
    guess = None
    for t in range(1, T):
        result = icp(
            scans[:, t],
            scans[:, t - 1],
            None if weights is None else weights[:, t],
            None if weights is None else weights[:, t - 1],
            init=guess,
            config=config,
            projection=projection,
        )
        guess = result.transform.detach()
        pose = pose @ result.transform
        poses.append(pose)
    return torch.stack(poses, dim=1)


def batched_steps(
    scans: torch.Tensor,
    weights: torch.Tensor | None = None,
    *,
    config: IcpParams | None = None,
    projection: SphericalProjection | None = None,
) -> torch.Tensor:
    """(B, T-1, 4, 4) relative motions of scan t into scan t-1's frame for B windows of T scans (shapes as
    `odometry`), all B (T-1) pairs registered in one ICP call from the identity."""
    B, T = scans.shape[:2]
    src, tgt = scans[:, 1:].flatten(0, 1), scans[:, :-1].flatten(0, 1)
    sw = tw = None
    if weights is not None:
        sw, tw = weights[:, 1:].flatten(0, 1), weights[:, :-1].flatten(0, 1)
    steps = icp(src, tgt, sw, tw, config=config, projection=projection).transform
    return steps.reshape(B, T - 1, 4, 4)


def chain(steps: torch.Tensor) -> torch.Tensor:
    """(B, T-1, 4, 4) relative motions -> (B, T, 4, 4) poses in the first scan's frame (differentiable)."""
    pose = se3.identity(steps.shape[0], dtype=steps.dtype, device=steps.device)
    poses = [pose]
    for t in range(steps.shape[1]):
        pose = pose @ steps[:, t]
        poses.append(pose)
    return torch.stack(poses, dim=1)


def odometry_sequence(scans: Iterable[torch.Tensor], *, config: IcpParams | None = None) -> Iterator[torch.Tensor]:
    """Poses of a stream of unorganised scans of any sizes ((N_t, 3) tensors, metres), one at a time.

    The same chaining as `odometry` (scan t to scan t-1, constant-velocity guess), for sequences too long
    or too ragged to stack into one window. Yields (4, 4) poses in the first scan's frame, without gradient.
    """
    pose, guess, previous = None, None, None
    with torch.no_grad():
        for scan in scans:
            if previous is None:
                pose = se3.identity(dtype=scan.dtype, device=scan.device)
            else:
                result = icp(scan[None], previous[None], init=guess, config=config)
                guess = result.transform
                pose = pose @ result.transform[0]
            previous = scan
            yield pose
