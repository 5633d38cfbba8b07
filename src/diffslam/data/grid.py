"""The bird's-eye-view grid of GndNet: cells over x, y around the sensor."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GridSpec:
    """A regular x-y grid. Cell [i, j] covers x in [x_min + i*cell, x_min + (i+1)*cell) and likewise y.

    GndNet's own grid is x, y in [-50, 50) m with 1 m cells (100 x 100).
    """

    x_min: float = -50.0
    x_max: float = 50.0
    y_min: float = -50.0
    y_max: float = 50.0
    cell: float = 1.0

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny) number of cells along x and y."""
        return (round((self.x_max - self.x_min) / self.cell), round((self.y_max - self.y_min) / self.cell))

    def cell_index(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ix, iy, inside) for points `xy` (N, >=2) in metres; ix, iy are int64 and valid where inside."""
        ix = np.floor((xy[:, 0] - self.x_min) / self.cell).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.y_min) / self.cell).astype(np.int64)
        nx, ny = self.shape
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        return ix, iy, inside

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(xc, yc): (nx,) and (ny,) cell-centre coordinates in metres."""
        nx, ny = self.shape
        return (self.x_min + (np.arange(nx) + 0.5) * self.cell, self.y_min + (np.arange(ny) + 0.5) * self.cell)
