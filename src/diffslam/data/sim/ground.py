"""The ground under one sequence's world: the terrain plus the road's cross-section (camber, curbs, sidewalks,
ditches, banks: `roadside`) sampled over the area the sensor can see, and a raster of where the road surface
is (it returns less light than the verges)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.data.sim.road import Road
from diffslam.data.sim.roadside import Roadside
from diffslam.data.sim.terrain import HeightField, Terrain


@dataclass(frozen=True)
class Ground:
    """`field` (the sampled terrain) and `road` (nx, ny) bool on the same grid: cells within the road's half
    width of its centreline."""

    field: HeightField
    road: np.ndarray

    @classmethod
    def build(cls, terrain: Terrain, road: Road, half_width: float, margin: float, cell: float = 0.5,
              roadside: Roadside | None = None, around: np.ndarray | None = None) -> Ground:
        """Sample the terrain (plus `roadside`'s cross-section, where given) over the bounding box of `around`
        (P, 2) world points (default: the road's centreline) grown by `margin` metres, and rasterise the road."""
        box = road.xy if around is None else around
        field = HeightField.sample(terrain, box.min(0) - margin, box.max(0) + margin, cell, roadside)
        mask = np.zeros(field.heights.shape, dtype=bool)
        r = int(np.ceil(half_width / cell))
        di, dj = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
        disk = (di**2 + dj**2) * cell**2 <= half_width**2
        di, dj = di[disk], dj[disk]
        centre = np.round((road.xy - field.origin) / cell).astype(np.int64)
        i = np.clip(centre[:, 0, None] + di[None], 0, mask.shape[0] - 1)
        j = np.clip(centre[:, 1, None] + dj[None], 0, mask.shape[1] - 1)
        mask[i.ravel(), j.ravel()] = True
        return cls(field, mask)

    def is_road(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool: whether world points (N, 2) lie on the road surface."""
        idx = np.round((xy - self.field.origin) / self.field.cell).astype(np.int64)
        i = np.clip(idx[:, 0], 0, self.road.shape[0] - 1)
        j = np.clip(idx[:, 1], 0, self.road.shape[1] - 1)
        return self.road[i, j]
