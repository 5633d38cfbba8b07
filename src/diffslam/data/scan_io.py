"""Reading one LiDAR scan from disk as (N, 4) float32 x, y, z, intensity, whatever its file format.

Formats: KITTI velodyne `.bin` (float32 x, y, z, reflectance records of 16 bytes), `.npy` ((N, >= 3) floats;
a missing 4th column reads as intensity 0), `.ply` and `.pcd` (through Open3D, once their header has been checked
against their body by `diffslam.data.cloud_headers`; intensity 0, or the red channel of the colours where present).
Every problem (missing file, truncated file, wrong shape or dtype, NaN/inf, an empty scan) is a `DataError` naming
the file. The size a file announces (its header; for `.bin`, its length) is checked against `max_points()`
(`DEFAULT_MAX_POINTS`, 10 million points, overridable with the environment variable `DIFFSLAM_MAX_SCAN_POINTS`)
before anything else is read, so a huge or sparse file is refused in milliseconds instead of filling memory.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from diffslam.data.cloud_headers import MAX_POINTS_ENV, pcd_point_count, ply_vertex_count
from diffslam.data.validate import check_points, require_file
from diffslam.errors import DataError, DiffslamError, ParamsError

FORMATS = (".bin", ".npy", ".ply", ".pcd")
DEFAULT_MAX_POINTS = 10_000_000
"""Largest scan read, in points: some 20 times a 128-beam sensor's sweep, 160 MB as float32 x, y, z, intensity."""
VALUES_PER_POINT = 4
"""A `.npy` scan may hold at most this many values per point of the cap in all (x, y, z, intensity): its header's
total size is checked, not only its rows, so a (1, 400000000) array is refused before it is read."""


def max_points() -> int:
    """The largest scan read: `DIFFSLAM_MAX_SCAN_POINTS` when set (a positive integer), else `DEFAULT_MAX_POINTS`."""
    text = os.environ.get(MAX_POINTS_ENV, "").strip()
    if not text:
        return DEFAULT_MAX_POINTS
    if not (text.isascii() and text.isdigit()) or int(text) < 1:  # '²' is a digit to str.isdigit, not to int
        raise ParamsError(f"{MAX_POINTS_ENV}={text!r}: expected a positive whole number of points")
    return int(text)


def _check_size(path: Path, points: int) -> None:
    if points > max_points():
        raise DataError(f"{path}: {points} points, more than the maximum of {max_points()} (raise it with "
                        f"{MAX_POINTS_ENV} if the scan is genuine)")


def read_bin(path: str | Path) -> np.ndarray:
    """A KITTI velodyne scan (N, 4) float32."""
    path = require_file(path, "scan file")
    size = path.stat().st_size
    if size % 16:
        raise DataError(f"{path}: truncated .bin scan ({size} bytes is not a multiple of 16, one float32 x4 record)")
    _check_size(path, size // 16)
    return check_points(np.fromfile(path, dtype=np.float32).reshape(-1, 4), path)


def _with_intensity(points: np.ndarray, path: Path) -> np.ndarray:
    if points.ndim == 2 and points.shape[1] == 3:
        points = np.concatenate((points, np.zeros((len(points), 1), points.dtype)), axis=1)
    return check_points(points, path)


def _npy_shape(path: Path) -> tuple[int, ...]:
    """The shape in a .npy file's header, checked against `max_points()` and the file's size before its data are
    read; `DataError` naming the file otherwise."""
    fmt = np.lib.format
    with open(path, "rb") as fh:
        version = fmt.read_magic(fh)
        read_header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _, dtype = read_header(fh)
        offset = fh.tell()
    if dtype.hasobject:
        raise ValueError("an object array (a pickle), not numbers")
    _check_size(path, shape[0] if shape else 1)
    values = int(np.prod(shape, dtype=np.int64))
    if values > VALUES_PER_POINT * max_points():
        raise DataError(f"{path}: the .npy header announces shape {shape}, {values} values, more than the maximum "
                        f"of {VALUES_PER_POINT * max_points()} ({VALUES_PER_POINT} per point x {max_points()} points; "
                        f"raise it with {MAX_POINTS_ENV} if the scan is genuine)")
    needed = values * dtype.itemsize
    if path.stat().st_size - offset < needed:
        raise DataError(f"{path}: truncated .npy: its header announces {shape} {dtype} ({needed} bytes), the file "
                        f"holds {path.stat().st_size - offset}")
    return shape


def read_npy(path: str | Path) -> np.ndarray:
    """An (N, 3) or (N, >= 4) float array stored as .npy; its header's shape is checked before its data are read."""
    path = require_file(path, "scan file")
    try:
        _npy_shape(path)
        array = np.load(path, allow_pickle=False)
    except DiffslamError:  # the file's own problem, or the size limit's variable (a ParamsError is a ValueError)
        raise
    except (OSError, ValueError, EOFError, MemoryError) as err:
        raise DataError(f"{path}: not a readable .npy array ({err or type(err).__name__})") from None
    return _with_intensity(array, path)


def read_open3d(path: str | Path) -> np.ndarray:
    """A .ply or .pcd point cloud through Open3D (imported once the header has passed its checks)."""
    path = require_file(path, "scan file")
    count = ply_vertex_count if path.suffix.lower() == ".ply" else pcd_point_count
    announced = count(path, max_points())
    if announced == 0:
        raise DataError(f"{path}: empty scan (the header announces no points)")
    import open3d as o3d
    cloud = o3d.io.read_point_cloud(str(path), format=path.suffix.lower()[1:], remove_nan_points=False,
                                    remove_infinite_points=False)
    xyz = np.asarray(cloud.points)
    if len(xyz) != announced:
        raise DataError(f"{path}: the header announces {announced} points, but {len(xyz)} could be read")
    intensity = np.asarray(cloud.colors)[:, :1] if cloud.has_colors() else np.zeros((len(xyz), 1))
    return check_points(np.concatenate((xyz, intensity), axis=1), path)


def read_scan(path: str | Path) -> np.ndarray:
    """(N, 4) float32 x, y, z, intensity of the scan at `path` (.bin, .npy, .ply or .pcd)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".bin":
        return read_bin(path)
    if suffix == ".npy":
        return read_npy(path)
    if suffix in (".ply", ".pcd"):
        return read_open3d(path)
    raise DataError(f"{path}: unknown scan format '{suffix}' (known: {', '.join(FORMATS)})")
