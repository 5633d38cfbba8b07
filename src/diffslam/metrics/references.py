"""Reference predictors that every table's trained model must beat, so that a verdict on the SLAM loss is informative.

Each is a pure function of the data a model would see, evaluated with the model's own protocol:

- Table 1 (GndNet, elevation in metres on the model's grid):
  `constant_elevation` - the training split's mean elevation, the same value in every cell;
  `ransac_plane` - Open3D's RANSAC `PointCloud.segment_plane` on one scan; the plane's height at each cell
  centre is the elevation, its inliers are the ground points.
- Tables 2 / A1 (DSLR, normalised polar images (N, 2, h, w)):
  `copy_input` - the dynamic scan itself; `mean_scan` - the mean static training image, for every frame;
  `oracle_fill` - the dynamic pixels replaced by the true static ones; `oracle_delete` - the dynamic pixels
  dropped (no return).
- Tables 4 / A2 (AE_lidar): `mean_scan` and `pooled_code` - each image average-pooled to as many values as
  the model's latent code, then upsampled back (bilinear): a trivial code of the autoencoder's own size.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import torch
import torch.nn.functional as F

from diffslam.data.grid import GridSpec
from diffslam.errors import DataError, ParamsError


def constant_elevation(train_elevation: np.ndarray | list[np.ndarray], shape: tuple[int, int]) -> np.ndarray:
    """(nx, ny) float32 map holding the mean of every known (finite) training elevation value (metres).

    train_elevation: (T, nx', ny') elevation grids of the training split (NaN = unknown), or a list of them.
    """
    values = np.concatenate([np.asarray(e, dtype=np.float64).ravel() for e in train_elevation])
    values = values[np.isfinite(values)]
    if values.size == 0:
        raise DataError("constant_elevation: the training elevation holds no finite value")
    return np.full(shape, values.mean(), dtype=np.float32)


@contextmanager
def _open3d_single_thread() -> Iterator[None]:
    """Open3D on one thread inside the block, its thread limit restored after. Its parallel RANSAC hands the
    seeded sampler's draws to the threads in whatever order they ask, so a seeded `segment_plane` still varies
    from run to run on some scans (github.com/isl-org/Open3D/issues/7270; measured: the RANSAC plane's Table 1 precision
    0.96397 and 0.96402 in two runs of the same data); on one thread the draws come in order."""
    import open3d as o3d  # on first use: it takes about a second to load

    previous = o3d.utility.get_max_threads()
    o3d.utility.set_max_threads(1)
    try:
        yield
    finally:
        o3d.utility.set_max_threads(previous)


def ransac_plane(points: np.ndarray, grid: GridSpec, *, distance_threshold: float = 0.15, ransac_n: int = 3,
                 iterations: int = 200, max_tilt_deg: float = 20.0, attempts: int = 4,
                 seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The dominant near-horizontal plane of one scan -> (elevation (nx, ny) float32 m, ground (N,) bool).

    points: (N, >=3) sensor-frame metres; rows of zeros (no return) and points off `grid` are ignored.
    Open3D's `segment_plane` finds the plane with most inliers within `distance_threshold`; a plane tilted
    more than `max_tilt_deg` from horizontal (a wall) is removed with its inliers and the search repeated,
    up to `attempts` times. The elevation of a cell is the plane's z at the cell centre; the ground points
    are the plane's inliers. Open3D's sampler is seeded with `seed` and runs on one thread, so the result is
    deterministic.
    """
    xyz = np.asarray(points, dtype=np.float64)[:, :3]
    _, _, inside = grid.cell_index(xyz)
    candidates = np.flatnonzero(inside & (np.abs(xyz).sum(1) > 0))
    import open3d as o3d  # on first use: it takes about a second to load

    o3d.utility.random.seed(seed)
    cos_max = math.cos(math.radians(max_tilt_deg))
    for _ in range(attempts):
        if candidates.size < max(ransac_n, 3):
            break
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz[candidates]))
        with _open3d_single_thread():
            (a, b, c, d), inliers = cloud.segment_plane(distance_threshold, ransac_n, iterations)
        inliers = candidates[np.asarray(inliers, dtype=np.int64)]
        if abs(c) / math.sqrt(a * a + b * b + c * c) >= cos_max:
            xc, yc = grid.centres()
            elevation = -(a * xc[:, None] + b * yc[None, :] + d) / c
            ground = np.zeros(len(xyz), dtype=bool)
            ground[inliers] = True
            return elevation.astype(np.float32), ground
        candidates = np.setdiff1d(candidates, inliers, assume_unique=True)
    raise DataError(f"ransac_plane: no plane within {max_tilt_deg} deg of horizontal in {attempts} attempts")


def copy_input(dynamic: torch.Tensor) -> torch.Tensor:
    """The dynamic (N, 2, h, w) polar images themselves, as the 'translation' (a copy)."""
    return dynamic.clone()


def oracle_fill(dynamic: torch.Tensor, static: torch.Tensor, region: torch.Tensor) -> torch.Tensor:
    """The dynamic (N, 2, h, w) images with the pixels of `region` (N, h, w) bool (the dynamic objects) replaced
    by the true static ones: what a perfect translator gives, the floor a learned one can reach."""
    return torch.where(region[:, None].to(dynamic.device), static, dynamic)


def oracle_delete(dynamic: torch.Tensor, region: torch.Tensor) -> torch.Tensor:
    """The dynamic (N, 2, h, w) images with the pixels of `region` (N, h, w) bool set to no return (0): what a
    perfect dynamic-point segmenter without inpainting gives."""
    return torch.where(region[:, None].to(dynamic.device), torch.zeros_like(dynamic), dynamic)


def mean_scan(train_static: torch.Tensor, count: int) -> torch.Tensor:
    """The mean of the (N, 2, h, w) static training images, repeated for `count` frames -> (count, 2, h, w)."""
    if train_static.ndim != 4 or train_static.shape[0] == 0:
        raise DataError(f"mean_scan: expected (N>0, C, h, w) training images, got {tuple(train_static.shape)}")
    return train_static.mean(0, keepdim=True).expand(count, -1, -1, -1).clone()


def pooled_shape(height: int, width: int, channels: int, latent: int) -> tuple[int, int]:
    """(ph, pw) with channels * ph * pw == latent, ph <= height, pw <= width, and pooling cells as square
    as possible (the factor pair minimising |log((height / ph) / (width / pw))|)."""
    if latent % channels:
        raise ParamsError(f"pooled_code: latent {latent} is not a multiple of the {channels} channels")
    per = latent // channels
    pairs = [(ph, per // ph) for ph in range(1, per + 1) if per % ph == 0 and ph <= height and per // ph <= width]
    if not pairs:
        raise ParamsError(f"pooled_code: {per} values per channel do not fit a {height} x {width} image")
    return min(pairs, key=lambda p: abs(math.log((height / p[0]) / (width / p[1]))))


def pool_code(images: torch.Tensor, latent: int) -> torch.Tensor:
    """(N, C, h, w) images -> (N, C, ph, pw) average-pooled codes with C * ph * pw == latent values each."""
    ph, pw = pooled_shape(images.shape[-2], images.shape[-1], images.shape[1], latent)
    return F.adaptive_avg_pool2d(images, (ph, pw))


def pooled_code(images: torch.Tensor, latent: int) -> torch.Tensor:
    """(N, C, h, w) images -> (N, C, h, w): `pool_code` upsampled back to the image size (bilinear)."""
    code = pool_code(images, latent)
    return F.interpolate(code, size=images.shape[-2:], mode="bilinear", align_corners=False)
