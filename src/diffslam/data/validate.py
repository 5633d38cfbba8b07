"""Checks of loaded arrays that turn bad input into `DataError`s naming the file and the problem."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from diffslam.errors import DataError
from diffslam.inputs import mark_input

MAX_COORDINATE = 1e9
"""Largest |x|, |y|, |z| (m) a point may have: beyond any survey coordinate, and far enough from float32's
limit (3.4e38) that squared distances between points stay finite."""


def require_file(path: str | Path, what: str = "file") -> Path:
    """`path` as a Path; `DataError` if it is not an existing file."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such {what}")
    mark_input(path)
    return path


def require_dir(path: str | Path, what: str = "folder") -> Path:
    """`path` as a Path; `DataError` if it is not an existing folder."""
    path = Path(path)
    if not path.is_dir():
        raise DataError(f"{path}: no such {what}")
    return path


def load_npy(path: str | Path) -> np.ndarray:
    """Read a .npy array (no pickles); `DataError` naming the file if it is missing or unreadable."""
    path = require_file(path)
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        raise DataError(f"{path}: not a readable .npy array ({err})") from None


def check_points(points: np.ndarray, source: str | Path, min_columns: int = 4) -> np.ndarray:
    """A point array (N, >= min_columns) of floats, finite and non-empty, returned as float32 (N, 4):
    x, y, z and the 4th column (intensity)."""
    if not isinstance(points, np.ndarray) or points.ndim != 2 or points.shape[1] < min_columns:
        shape = getattr(points, "shape", None)
        raise DataError(f"{source}: expected points of shape (N, {min_columns}), got {shape}")
    if not np.issubdtype(points.dtype, np.floating):
        raise DataError(f"{source}: expected floating-point points, got dtype {points.dtype}")
    if len(points) == 0:
        raise DataError(f"{source}: empty scan (no points)")
    bad = ~np.isfinite(points[:, :4]).all(axis=1)
    if bad.any():
        raise DataError(f"{source}: {int(bad.sum())} point(s) hold NaN or inf (first at row {int(np.argmax(bad))})")
    far = (np.abs(points[:, :3]) > MAX_COORDINATE).any(axis=1)
    if far.any():
        raise DataError(f"{source}: {int(far.sum())} point(s) lie beyond {MAX_COORDINATE:.0e} m (first at row "
                        f"{int(np.argmax(far))}); coordinates must be metres")
    with np.errstate(over="ignore"):
        out = np.ascontiguousarray(points[:, :4], dtype=np.float32)
    if not np.isfinite(out).all():
        raise DataError(f"{source}: values beyond the float32 range (intensity or coordinates)")
    return out


def check_shape(array: np.ndarray, shape: tuple, source: str | Path, what: str) -> np.ndarray:
    """`DataError` unless `array` has `shape` (None entries match any size)."""
    ok = array.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, array.shape, strict=False))
    if not ok:
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise DataError(f"{source}: {what} of shape {array.shape}, expected {want}")
    return array


def check_finite(array: np.ndarray, source: str | Path, what: str) -> np.ndarray:
    """`DataError` if `array` is not of real numbers or holds NaN or inf."""
    if not np.issubdtype(array.dtype, np.number) or np.issubdtype(array.dtype, np.complexfloating):
        raise DataError(f"{source}: {what} of dtype {array.dtype}, expected real numbers")
    if not np.isfinite(array).all():
        raise DataError(f"{source}: {what} holds NaN or inf")
    return array
