"""DSLR's CARLA-64 / ARD-16 blocks: paired `s{i}.npy` (static) and `d{i}.npy` (dynamic) range-image blocks.

Each block is either (N, H, W, 4) x, y, z, intensity or already polar (N, 2, H, W) with channels planar
distance sqrt(x^2 + y^2) and height z (Caccia et al.'s preprocessing; intensity then reads as 0). Values are
imported as stored (DSLR's files may be scaled by a global maximum). The files hold no labels (UNLABELLED),
no poses (NaN) and no elevation (NaN).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from diffslam.data.benchmark import Sequence
from diffslam.data.formats import register_format
from diffslam.data.frame import UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.data.projection import SphericalProjection
from diffslam.data.validate import check_finite, require_file
from diffslam.errors import DataError


def block_files(root: str | Path, name: str) -> tuple[Path, Path]:
    """(static, dynamic) files of block `name` ("09" -> s9.npy, d9.npy)."""
    try:
        index = int(name)
    except ValueError:
        raise DataError(f"DSLR block names are integers, got '{name}'") from None
    root = Path(root)
    return require_file(root / f"s{index}.npy", "DSLR block"), require_file(root / f"d{index}.npy", "DSLR block")


@np.errstate(over="ignore", invalid="ignore")  # values beyond float32 become inf, refused at the end
def block_to_images(block: np.ndarray, projection: SphericalProjection, source: Path) -> np.ndarray:
    """(N, H, W, 5) float32 images from a block in either layout; `DataError` naming `source` unless finite."""
    h, w = projection.height, projection.width
    if block.ndim == 4 and block.shape[1:] == (h, w, 4):
        xyz, intensity = block[..., :3].astype(np.float32), block[..., 3].astype(np.float32)
    elif block.ndim == 4 and block.shape[1:] == (2, h, w):
        c = np.arange(w)
        az = np.pi * (1.0 - 2.0 * (c + 0.5) / w)
        d, z = block[:, 0].astype(np.float32), block[:, 1].astype(np.float32)
        xyz = np.stack((d * np.cos(az), d * np.sin(az), z), axis=-1).astype(np.float32)
        intensity = np.zeros(d.shape, np.float32)
    else:
        raise DataError(f"{source}: block of shape {block.shape}, expected (N, {h}, {w}, 4) or (N, 2, {h}, {w}) "
                        "(set the set's sensor beams/width to the data's)")
    out = np.empty((*xyz.shape[:-1], 5), np.float32)
    out[..., :3] = xyz
    out[..., 3] = np.linalg.norm(xyz, axis=-1)
    out[..., 4] = intensity
    return check_finite(out, source, "block (beyond float32's range)")


@register_format("dslr")
def load_dslr_block(root: str | Path, name: str, projection: SphericalProjection, grid: GridSpec,
                    limit: int | None = None) -> Sequence:
    """Block `name` of a DSLR folder: the first `limit` (all if None) paired scans."""
    static_file, dynamic_file = block_files(root, name)
    try:
        static = np.load(static_file, mmap_mode="r", allow_pickle=False)[:limit]
        dynamic = np.load(dynamic_file, mmap_mode="r", allow_pickle=False)[:limit]
    except (OSError, ValueError, EOFError, IndexError) as err:  # IndexError: a 0-d array
        raise DataError(f"{static_file.parent}: unreadable DSLR block '{name}' ({err})") from None
    for file, block in ((static_file, static), (dynamic_file, dynamic)):
        if not np.issubdtype(block.dtype, np.number) or np.issubdtype(block.dtype, np.complexfloating):
            raise DataError(f"{file}: block of dtype {block.dtype}, expected real numbers")
    if len(static) != len(dynamic):
        raise DataError(f"{dynamic_file}: {len(dynamic)} scans, but {static_file.name} has {len(static)}")
    sta = block_to_images(np.asarray(static), projection, static_file)
    dyn = block_to_images(np.asarray(dynamic), projection, dynamic_file)
    n = len(dyn)
    labels = np.full(dyn.shape[:3], UNLABELLED, np.int8)
    return Sequence(name, dyn, sta, labels, np.full((n, 4, 4), np.nan), np.full((n, *grid.shape), np.nan, np.float32))
