"""Pillars: GndNet's point encoding of a LiDAR scan into a bird's-eye pseudo-image.

Each point inside the grid and the height band becomes a 9-vector: x, y, z, intensity, its offsets to the
mean of its pillar's points (3) and to the pillar's centre (2). A shared linear layer + batch norm + ReLU
(PointPillars' and GndNet's PFN layer) embeds every point and the maximum over a pillar's points is that
cell's feature; empty cells are zero. The batch norm matters: the raw features mix metres of position
(up to tens of metres) with centimetre offsets, and without it the offsets that carry the ground's
height within a cell barely move the embedding.

GndNet caps pillars at 100 points and 10000 pillars to fit fixed-size tensors; here the maximum is a
scatter-reduce over all points of a cell, which needs no cap (the max of ReLU outputs is then exact).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from diffslam.data.grid import GridSpec

POINT_FEATURES = 9


@dataclass
class PillarInput:
    """A batch of scans encoded for the pillar net.

    features: (N, 9) float point features (metres; intensity as given).
    cell:     (N,) int64 flat cell index `b * nx * ny + ix * ny + iy` of each point.
    batch_size, shape: B and (nx, ny) of the pseudo-image.
    """

    features: torch.Tensor
    cell: torch.Tensor
    batch_size: int
    shape: tuple[int, int]

    def to(self, device: torch.device | str) -> PillarInput:
        return PillarInput(self.features.to(device), self.cell.to(device), self.batch_size, self.shape)


def point_cells(points: torch.Tensor, grid: GridSpec, z_min: float, z_max: float) -> torch.Tensor:
    """(N, >=3) points in metres -> (N,) int64 flat cell index `ix * ny + iy`, -1 outside the grid or band."""
    nx, ny = grid.shape
    ix = torch.floor((points[:, 0] - grid.x_min) / grid.cell).long()
    iy = torch.floor((points[:, 1] - grid.y_min) / grid.cell).long()
    inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny) & (points[:, 2] >= z_min) & (points[:, 2] < z_max)
    return torch.where(inside, ix * ny + iy, torch.full_like(ix, -1))


def pillar_features(points: torch.Tensor, cells: torch.Tensor, grid: GridSpec) -> torch.Tensor:
    """The 9 GndNet point features of points (N, 4) [x, y, z, intensity] with their cells (N,) (all >= 0)."""
    nx, ny = grid.shape
    n_cells = nx * ny
    count = torch.zeros(n_cells, dtype=points.dtype, device=points.device).index_add_(
        0, cells, torch.ones_like(points[:, 0]))
    sums = torch.zeros(n_cells, 3, dtype=points.dtype, device=points.device).index_add_(0, cells, points[:, :3])
    mean = sums[cells] / count[cells, None]
    centre_x = grid.x_min + (torch.div(cells, ny, rounding_mode="floor").to(points.dtype) + 0.5) * grid.cell
    centre_y = grid.y_min + ((cells % ny).to(points.dtype) + 0.5) * grid.cell
    centre = torch.stack((centre_x, centre_y), dim=-1)
    return torch.cat((points[:, :4], points[:, :3] - mean, points[:, :2] - centre), dim=-1)


def encode_scans(scans: list[torch.Tensor], grid: GridSpec, z_min: float, z_max: float) -> PillarInput:
    """A list of B scans, each (N_b, 4) [x, y, z, intensity] (rows of zeros = no return are dropped),
    -> the batch's `PillarInput`."""
    nx, ny = grid.shape
    feats, cells = [], []
    for b, pts in enumerate(scans):
        cell = point_cells(pts, grid, z_min, z_max)
        keep = (cell >= 0) & (pts[:, :3].abs().sum(-1) > 0)
        feats.append(pillar_features(pts[keep], cell[keep], grid))
        cells.append(cell[keep] + b * nx * ny)
    return PillarInput(torch.cat(feats), torch.cat(cells), len(scans), (nx, ny))


class PillarFeatureNet(nn.Module):
    """Linear(9 -> C) + BatchNorm + ReLU per point, max over the points of each cell, scattered to
    (B, C, nx, ny)."""

    def __init__(self, channels: int):
        super().__init__()
        self.linear = nn.Linear(POINT_FEATURES, channels, bias=False)
        self.norm = nn.BatchNorm1d(channels)

    def forward(self, batch: PillarInput) -> torch.Tensor:
        emb = torch.relu(self.norm(self.linear(batch.features)))
        nx, ny = batch.shape
        image = emb.new_zeros(batch.batch_size * nx * ny, emb.shape[1])
        image = image.scatter_reduce(0, batch.cell[:, None].expand_as(emb), emb, reduce="amax", include_self=True)
        return image.view(batch.batch_size, nx, ny, -1).permute(0, 3, 1, 2).contiguous()
