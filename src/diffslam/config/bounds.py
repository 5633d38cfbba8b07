"""Cross-field rules and size bounds of the params sections: what the code can use, checked when the file is
read (`check-params` and every command), so a value that would give an empty sweep, an empty grid or an
allocation of terabytes is one line naming the key instead of a traceback, or of a silently empty benchmark.

The bounds are generous (the paper's scale is far inside them); they refuse what no sensor or grid has, and a
simulated sequence whose arrays would not fit in memory (`sequence_bytes`, estimated from the same shapes
`diffslam.data.sim.world.simulate_sequence` allocates).
"""

from __future__ import annotations

import math

MAX_RANGE_M = 1000.0
"""Farthest simulated return (no automotive LiDAR reaches 300 m): the world is sampled within it of the drive."""
MAX_PIXELS = 1 << 22
"""Largest range image, beams x width (a 128-beam, 2048-column sensor has 262,144 pixels)."""
MAX_GRID_CELLS = 1 << 22
"""Largest bird's-eye grid, cells (the default 100 m x 100 m of 1 m cells has 10,000)."""
MAX_SEQUENCE_BYTES = 32 << 30
"""Largest simulated sequence held in memory while it is built (the paper's 2048 sweeps of 64 x 1024: 5.8 GB)."""
GROUND_CELL_M = 0.5
"""The simulator's ground raster spacing (`diffslam.data.sim.ground.Ground.build`)."""
SWEEP_BYTES_PER_PIXEL = 2 * 5 * 4 + 1 + 2
"""Dynamic and static (x, y, z, range, intensity) float32, the label int8, the relative speed float16."""


def ordered(lo: float, hi: float, lo_name: str, hi_name: str, strict: bool = True) -> None:
    """`ValueError` unless lo < hi (lo <= hi when not `strict`)."""
    if lo > hi or (strict and lo == hi):
        relation = "smaller than" if strict else "at most"
        raise ValueError(f"{lo_name} ({lo:g}) must be {relation} {hi_name} ({hi:g})")


def interval(pair: tuple[float, float], positive: bool = False) -> tuple[float, float]:
    """A (low, high) range key: both >= 0 (> 0 when `positive`), low <= high; `ValueError` otherwise (pydantic
    names the key)."""
    lo, hi = pair
    if lo < 0 or (positive and lo <= 0):
        raise ValueError(f"the low end {lo:g} must be {'> 0' if positive else '>= 0'}")
    ordered(lo, hi, "the low end", "the high end", strict=False)
    return pair


def grid_cells(x_min: float, x_max: float, y_min: float, y_max: float, cell: float) -> int:
    """The cells of a grid (as `diffslam.data.grid.GridSpec.shape` counts them); `ValueError` when it is empty,
    or larger than `MAX_GRID_CELLS`."""
    ordered(x_min, x_max, "x_min", "x_max")
    ordered(y_min, y_max, "y_min", "y_max")
    nx, ny = round((x_max - x_min) / cell), round((y_max - y_min) / cell)
    if nx < 1 or ny < 1:
        raise ValueError(f"cell ({cell:g}) is larger than the grid ({x_max - x_min:g} x {y_max - y_min:g} m): "
                         f"no cell at all")
    if nx * ny > MAX_GRID_CELLS:
        raise ValueError(f"cell ({cell:g}) gives {nx} x {ny} = {nx * ny} cells, more than the maximum of "
                         f"{MAX_GRID_CELLS}")
    return nx * ny


def sequence_bytes(frames: int, pixels: int, cells: int, drive_m: float, max_range: float) -> float:
    """Bytes a simulated sequence of `frames` sweeps of `pixels` each, with a `cells` elevation grid per frame,
    holds while it is built: its sweeps, its grids, and the ground raster over the box of a drive of `drive_m`
    metres grown by the sensor's range (a path of length L fits in a box of at most (L / sqrt 2)^2)."""
    margin = max_range + 10.0
    side = drive_m / math.sqrt(2) + 2 * margin
    ground = (side / GROUND_CELL_M) ** 2 * (8 + 8 + 1)  # heights, their slope bound's diffs, the road mask
    return frames * (pixels * SWEEP_BYTES_PER_PIXEL + cells * 4) + ground


def gib(n: float) -> str:
    """`n` bytes in GiB, for messages."""
    return f"{n / (1 << 30):.3g} GiB"
