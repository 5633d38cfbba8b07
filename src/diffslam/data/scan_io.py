"""Reading one LiDAR scan from disk as (N, 4) float32 x, y, z, intensity, whatever its file format.

Formats: KITTI velodyne `.bin` (float32 x, y, z, reflectance records of 16 bytes), `.npy` ((N, >= 3) floats;
a missing 4th column reads as intensity 0), `.ply` and `.pcd` (through Open3D, once their header has been checked
against their body by `diffslam.data.cloud_headers`; intensity 0, or the red channel of the colours where present).
Every problem (missing file, truncated file, wrong shape or dtype, NaN/inf, an empty scan) is a `DataError` naming
the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from diffslam.data.cloud_headers import pcd_point_count, ply_vertex_count
from diffslam.data.validate import check_points, load_npy, require_file
from diffslam.errors import DataError

FORMATS = (".bin", ".npy", ".ply", ".pcd")


def read_bin(path: str | Path) -> np.ndarray:
    """A KITTI velodyne scan (N, 4) float32."""
    path = require_file(path, "scan file")
    size = path.stat().st_size
    if size % 16:
        raise DataError(f"{path}: truncated .bin scan ({size} bytes is not a multiple of 16, one float32 x4 record)")
    return check_points(np.fromfile(path, dtype=np.float32).reshape(-1, 4), path)


def _with_intensity(points: np.ndarray, path: Path) -> np.ndarray:
    if points.ndim == 2 and points.shape[1] == 3:
        points = np.concatenate((points, np.zeros((len(points), 1), points.dtype)), axis=1)
    return check_points(points, path)


def read_npy(path: str | Path) -> np.ndarray:
    """An (N, 3) or (N, >= 4) float array stored as .npy."""
    path = Path(path)
    return _with_intensity(load_npy(path), path)


def read_open3d(path: str | Path) -> np.ndarray:
    """A .ply or .pcd point cloud through Open3D."""
    import open3d as o3d

    path = require_file(path, "scan file")
    announced = ply_vertex_count(path) if path.suffix.lower() == ".ply" else pcd_point_count(path)
    if announced == 0:
        raise DataError(f"{path}: empty scan (the header announces no points)")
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
