"""Caccia et al.'s range-image preprocessing, used by AE_lidar and DSLR, and its inverse to metric points.

An organised scan (T, H, W, 5) [x, y, z, range, intensity] in metres becomes a polar image (T, 2, h, w) with
channels (planar distance d = sqrt(x^2 + y^2), height z), divided by one global maximum (so geometry keeps
its shape and the Chamfer distance is in these normalised units): rows `row_start:row_stop`, every
`column_step`-th column, returns nearer than `min_planar_radius_m` dropped, values clipped to
`max_range_m`, holes (no return) filled along each row from the nearest valid column.

The kept columns keep their true azimuths (`RangeLayout.azimuths`) for polar -> xyz; `RangeLayout.projection`
is the reduced beam model (h rows, w columns) that projective association uses: every kept column's azimuth
falls inside its reduced column, so association is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from diffslam.data.projection import SphericalProjection, polar_to_xyz
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.range_images.config import CropParams, PreprocessParams


@dataclass(frozen=True)
class RangeLayout:
    """The geometry of preprocessed images: which rows/columns of the sensor they keep, and the scale."""

    projection: SphericalProjection
    azimuths: tuple[float, ...]
    scale_m: float

    @classmethod
    def from_sensor(cls, sensor: SphericalProjection, crop: CropParams, scale_m: float) -> RangeLayout:
        """The layout of `crop` applied to `sensor`'s full beam model, with normalising scale `scale_m`."""
        if crop.row_stop > sensor.height:
            raise ParamsError(f"crop rows {crop.row_start}:{crop.row_stop} exceed the sensor's {sensor.height} beams")
        if sensor.width % crop.column_step:
            raise ParamsError(f"sensor width {sensor.width} is not a multiple of column_step {crop.column_step}")
        width = sensor.width // crop.column_step
        full_az = sensor.azimuths(torch.zeros((), dtype=torch.float64))
        reduced = SphericalProjection(sensor.elevation_deg[crop.row_start:crop.row_stop], width)
        return cls(reduced, tuple(full_az[:: crop.column_step].tolist()), float(scale_m))

    def to_xyz(self, polar: torch.Tensor) -> torch.Tensor:
        """(..., 2, h, w) normalised polar images -> (..., h, w, 3) points in metres (differentiable)."""
        az = torch.tensor(self.azimuths, dtype=polar.dtype, device=polar.device)
        return polar_to_xyz(polar * self.scale_m, az)


def crop_scans(scans: np.ndarray, crop: CropParams, source: str = "scans") -> np.ndarray:
    """(T, H, W, C) organised scans -> (T, h, w, C): the kept rows and every `column_step`-th column."""
    if scans.ndim != 4 or scans.shape[-1] < 3:
        raise DataError(f"{source}: expected (T, H, W, >=3) organised scans, got shape {scans.shape}")
    if crop.row_stop > scans.shape[1]:
        raise DataError(f"{source}: crop rows {crop.row_start}:{crop.row_stop} exceed its {scans.shape[1]} rows")
    return scans[:, crop.row_start:crop.row_stop, :: crop.column_step]


def fill_row_holes(polar: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Fill invalid pixels of (T, 2, h, w) `polar` from the nearest valid pixel of the same row.

    valid: (T, h, w) bool. Rows without any valid pixel stay zero. Ties go to the left neighbour.
    """
    t, _, h, w = polar.shape
    cols = np.broadcast_to(np.arange(w), (t, h, w))
    left = np.maximum.accumulate(np.where(valid, cols, -1), axis=-1)
    right = np.flip(np.minimum.accumulate(np.flip(np.where(valid, cols, w), -1), axis=-1), -1)
    use_left = (left >= 0) & ((right >= w) | (cols - left <= right - cols))
    source = np.where(use_left, left, right)
    has_any = valid.any(-1, keepdims=True) & np.ones_like(valid)
    source = np.where(has_any, source, 0)
    filled = np.take_along_axis(polar, np.broadcast_to(source[:, None], polar.shape), axis=-1)
    return np.where(has_any[:, None], filled, 0.0).astype(polar.dtype)


def _returns(cropped: np.ndarray, planar: np.ndarray, params: PreprocessParams) -> np.ndarray:
    """(T, h, w) bool: the cropped float32 scans' pixels that hold a return at least `min_planar_radius_m` away
    (`planar`: their planar distances d)."""
    return (planar >= params.min_planar_radius_m) & (np.abs(cropped[..., :3]).sum(-1) > 0)


def real_returns(scans: np.ndarray, crop: CropParams, params: PreprocessParams, source: str = "scans") -> np.ndarray:
    """(T, H, W, >=3) organised scans -> (T, h, w) bool: the pixels of `to_polar`'s images that hold a return of
    the scan itself. Every other pixel of a hole-filled image is a copy of its row's nearest return (points at a
    range fixed to the sensor, which move with it): whatever turns the images into points for an odometry or a
    map keeps only these."""
    cropped = crop_scans(scans, crop, source).astype(np.float32)
    return _returns(cropped, np.hypot(cropped[..., 0], cropped[..., 1]), params)


def planar_maximum(scans: np.ndarray, params: PreprocessParams) -> float:
    """The global maximum (metres) that normalises a dataset: the largest clipped |d| or |z| of its scans."""
    xyz = scans[..., :3].astype(np.float64)
    d = np.minimum(np.hypot(xyz[..., 0], xyz[..., 1]), params.max_range_m)
    z = np.minimum(np.abs(xyz[..., 2]), params.max_range_m)
    peak = float(max(d.max(initial=0.0), z.max(initial=0.0)))
    if not np.isfinite(peak) or peak <= 0:
        raise DataError("scans hold no returns: cannot set the normalising maximum")
    return peak


def to_polar(scans: np.ndarray, crop: CropParams, params: PreprocessParams, scale_m: float,
             source: str = "scans") -> np.ndarray:
    """(T, H, W, >=3) organised xyz scans (range 0 / origin where no return) -> (T, 2, h, w) float32
    normalised polar images (d, z) / scale_m, cropped, near returns dropped, clipped, holes filled."""
    cropped = crop_scans(scans, crop, source).astype(np.float32)
    if not np.isfinite(cropped[..., :3]).all():
        raise DataError(f"{source}: scans hold NaN or inf coordinates")
    d = np.hypot(cropped[..., 0], cropped[..., 1])
    z = cropped[..., 2]
    valid = _returns(cropped, d, params)
    d = np.clip(d, 0.0, params.max_range_m)
    z = np.clip(z, -params.max_range_m, params.max_range_m)
    polar = np.stack((np.where(valid, d, 0.0), np.where(valid, z, 0.0)), axis=1) / np.float32(scale_m)
    polar = polar.astype(np.float32)
    return fill_row_holes(polar, valid) if params.fill_holes else polar
