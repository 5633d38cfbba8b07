"""The point-to-plane pieces both ICP solvers share: the result type, input checks, coordinate-plane
arithmetic, the damped solve of the 6 x 6 system and the degeneracy warning.

Twists are `[v, w]` (translation first), left-multiplied: `T <- exp(xi) T` maps source points into the
target frame.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import torch

from diffslam.errors import DataError
from diffslam.slam.soft_lm import damping_floor

MIN_CORRESPONDENCES = 6.0  # a 6-DoF solve needs at least six (weighted) correspondences


@dataclass
class IcpResult:
    """transform: (B, 4, 4) maps source points into the target frame; error: (B,) weighted mean squared
    point-to-plane residual (m^2) at the last association; correspondences: (B,) weighted count there."""

    transform: torch.Tensor
    error: torch.Tensor
    correspondences: torch.Tensor
    iterations: int  # torch: soft-LM iterations run (fewer once converged, `tolerance`); open3d: the cap given


def point_validity(points: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
    """(..., 3) points and optional (...) weights -> (...) bool: a return (not all zeros) with weight > 0."""
    valid = points.detach().abs().sum(-1) > 0
    if weights is not None:
        valid = valid & (weights.detach() > 0)
    return valid


def check_scans(points: torch.Tensor, weights: torch.Tensor | None, name: str) -> None:
    """Raise `DataError` naming `name` on a wrong shape or non-finite values."""
    if points.ndim not in (3, 4) or points.shape[-1] != 3:
        raise DataError(f"{name}: expected (B, N, 3) or (B, H, W, 3) points, got shape {tuple(points.shape)}")
    if not torch.isfinite(points).all():
        raise DataError(f"{name}: points hold NaN or inf")
    if weights is not None:
        if weights.shape != points.shape[:-1]:
            raise DataError(f"{name}: weights of shape {tuple(weights.shape)} do not match points "
                            f"{tuple(points.shape)}")
        if not torch.isfinite(weights).all():
            raise DataError(f"{name}: weights hold NaN or inf")


def to_planes(points: torch.Tensor) -> torch.Tensor:
    """(B, N, 3) points -> (3, B, N) contiguous coordinate planes: per-point arithmetic on whole planes runs
    ~1.6 x faster on CPU than on the interleaved x, y, z of (B, N, 3), and every iteration does a lot of it."""
    return points.permute(2, 0, 1).contiguous()


def transform_planes(T: torch.Tensor, planes: torch.Tensor) -> torch.Tensor:
    """(B, 4, 4) transforms applied to (3, B, N) point planes -> (3, B, N) (as a (B, 3, N) product viewed as
    planes: a batched matrix product is the fastest CPU form here, ahead of `einsum` and written-out rows)."""
    return torch.bmm(T[:, :3, :3], planes.transpose(0, 1)).transpose(0, 1) + T[:, :3, 3].T[..., None]


def dot(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """(3, B, N) planes -> (B, N) dot products of their vectors."""
    m = a * b
    return m[0] + m[1] + m[2]


def solve_damped(H, g, damping):
    """xi = (H + (damping + floor) I)^-1 g, the floor `soft_lm.damping_floor` of H's mean diagonal (the
    compiled kernel adds the same one)."""
    eye = torch.eye(6, dtype=H.dtype, device=H.device)
    floor = damping_floor(torch.diagonal(H, dim1=-2, dim2=-1).mean(-1).detach(), 1)
    return torch.linalg.solve(H + (damping + floor)[:, None, None] * eye, g[..., None])[..., 0]


def warn_if_degenerate(count: torch.Tensor, H: torch.Tensor) -> None:
    with torch.no_grad():
        few = bool((count < MIN_CORRESPONDENCES).any())
        eig = torch.linalg.eigvalsh(H.double())
        flat = bool((eig[:, 0] <= 1e-8 * eig[:, -1].clamp_min(1e-30)).any())
    if few:
        warnings.warn("ICP: fewer than 6 weighted correspondences in some pair; its transform is unconstrained",
                      RuntimeWarning, stacklevel=3)
    elif flat:
        warnings.warn("ICP: degenerate geometry (e.g. a single plane) in some pair; the transform is "
                      "unconstrained along some directions", RuntimeWarning, stacklevel=3)
