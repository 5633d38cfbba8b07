"""Spherical projection between organised range images and points, in torch and differentiable.

A spinning LiDAR's scan is an H x W range image: row r is the beam with elevation angle
`elevation_deg[r]` (row 0 the top beam), column c the azimuth
`azimuth = pi * (1 - 2 * (c + 0.5) / W)` (column 0 looks backwards-left at +pi, the middle column
forwards along +x, angles decreasing clockwise seen from above, as KITTI's range projections).
Points are (..., 3) x, y, z in metres in the sensor frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch


@dataclass(frozen=True)
class SphericalProjection:
    """The beam model of a spinning LiDAR: one elevation angle per row, W equally spaced columns."""

    elevation_deg: tuple[float, ...]
    width: int

    @classmethod
    def uniform(cls, beams: int, fov_up_deg: float, fov_down_deg: float, width: int) -> SphericalProjection:
        """Beams equally spaced from `fov_up_deg` (top row) to `fov_down_deg` (bottom row)."""
        return cls(tuple(np.linspace(fov_up_deg, fov_down_deg, beams).tolist()), width)

    @property
    def height(self) -> int:
        return len(self.elevation_deg)

    def _elevations(self, like: torch.Tensor) -> torch.Tensor:
        return torch.deg2rad(torch.tensor(self.elevation_deg, dtype=like.dtype, device=like.device))

    def azimuths(self, like: torch.Tensor) -> torch.Tensor:
        """(W,) column azimuths in radians."""
        c = torch.arange(self.width, dtype=like.dtype, device=like.device)
        return math.pi * (1.0 - 2.0 * (c + 0.5) / self.width)

    def ray_directions(self, like: torch.Tensor) -> torch.Tensor:
        """(H, W, 3) unit ray directions of every pixel."""
        el = self._elevations(like)[:, None]
        az = self.azimuths(like)[None, :]
        return torch.stack(
            (torch.cos(el) * torch.cos(az), torch.cos(el) * torch.sin(az), torch.sin(el).expand(-1, az.shape[-1])),
            dim=-1,
        )

    def unproject(self, ranges: torch.Tensor) -> torch.Tensor:
        """(..., H, W) ranges in metres -> (..., H, W, 3) points; pixels with range 0 map to the origin."""
        return ranges[..., None] * self.ray_directions(ranges)

    def project(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(..., 3) points -> (row, col, range): int64 pixel indices (row -1 where outside the beams) and
        float ranges. Rows go to the nearest beam angle; indices carry no gradient, ranges do."""
        rng = torch.linalg.vector_norm(points, dim=-1)
        with torch.no_grad():
            az = torch.atan2(points[..., 1], points[..., 0])
            col = torch.floor((1.0 - az / math.pi) * 0.5 * self.width).long().clamp_(0, self.width - 1)
            el = torch.asin((points[..., 2] / rng.clamp_min(1e-9)).clamp(-1.0, 1.0))
            beams = self._elevations(points)
            row = torch.argmin((el[..., None] - beams).abs(), dim=-1)
            spacing = (beams[:-1] - beams[1:]).abs().max() if self.height > 1 else torch.tensor(0.1)
            outside = (el > beams.max() + spacing) | (el < beams.min() - spacing) | (rng <= 0)
            row = torch.where(outside, torch.full_like(row, -1), row)
        return row, col, rng


def polar_to_xyz(polar: torch.Tensor, azimuth: torch.Tensor) -> torch.Tensor:
    """(..., 2, H, W) polar range images (planar distance d = sqrt(x^2 + y^2), height z), as DSLR and
    Caccia et al. store them, with (W,) column azimuths -> (..., H, W, 3) xyz."""
    d, z = polar[..., 0, :, :], polar[..., 1, :, :]
    return torch.stack((d * torch.cos(azimuth), d * torch.sin(azimuth), z), dim=-1)


def xyz_to_polar(xyz: torch.Tensor) -> torch.Tensor:
    """(..., H, W, 3) xyz -> (..., 2, H, W) polar (planar distance, height)."""
    d = torch.sqrt((xyz[..., 0] ** 2 + xyz[..., 1] ** 2).clamp_min(1e-12))
    d = torch.where(xyz[..., :2].abs().sum(-1) > 0, d, torch.zeros_like(d))
    return torch.stack((d, xyz[..., 2]), dim=-3)
