"""GndNet's processed SemanticKITTI format: `reduced_velo/<frame>.npy` (N x 4 float32 x, y, z, intensity, z
shifted up by the LiDAR height, 1.733 m) and `gnd_labels/<frame>.npy` (100 x 100 elevation in metres on GndNet's
1 m grid over [-50, 50] m, in the same shifted frame, indexed [y cell, x cell]).

Frames are returned in the sensor frame (the shift undone) and with elevation indexed [x cell, y cell] as
`GridSpec` (the files' grids transposed), so they match every other source. The format has
no per-point labels and no poses: labels are None (UNLABELLED in range images), poses NaN.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from diffslam.data.benchmark import Sequence
from diffslam.data.formats import register_format
from diffslam.data.frame import LidarFrame
from diffslam.data.grid import GridSpec
from diffslam.data.organise import to_range_image
from diffslam.data.projection import SphericalProjection
from diffslam.data.validate import check_finite, check_points, check_shape, load_npy, require_dir
from diffslam.errors import DataError

LIDAR_HEIGHT_M = 1.733
"""GndNet's upward shift of the cloud (the HDL-64's mounting height on the KITTI car)."""
GRID_SHAPE = (100, 100)


def load_gndnet_frames(root: str | Path, limit: int | None = None,
                       lidar_height: float = LIDAR_HEIGHT_M) -> list[LidarFrame]:
    """Frames of one GndNet folder (holding `reduced_velo/` and `gnd_labels/`), sorted by file name."""
    root = Path(root)
    velo = sorted(require_dir(root / "reduced_velo").glob("*.npy"))[:limit]
    labels_dir = require_dir(root / "gnd_labels")
    if not velo:
        raise DataError(f"{root / 'reduced_velo'}: no .npy scans")
    frames = []
    for scan in velo:
        points = check_points(load_npy(scan), scan).copy()
        points[:, 2] -= lidar_height
        label_file = labels_dir / scan.name
        elevation = check_shape(load_npy(label_file), GRID_SHAPE, label_file, "elevation grid")
        check_finite(elevation, label_file, "elevation grid")
        frames.append(LidarFrame(points=points, elevation=(elevation.T - lidar_height).astype(np.float32),
                                 source=str(scan)))
    return frames


def load_gndnet_sequence(root: str | Path, name: str, projection: SphericalProjection,
                         limit: int | None = None) -> Sequence:
    """A GndNet folder organised into range images of `projection` (no static twins: `static` = `dynamic`)."""
    frames = load_gndnet_frames(root, limit)
    images = [to_range_image(f.points, projection) for f in frames]
    dyn = np.stack([img for img, _ in images])
    labels = np.stack([lab for _, lab in images])
    elevation = np.stack([f.elevation for f in frames])
    return Sequence(name, dyn, dyn.copy(), labels, np.full((len(frames), 4, 4), np.nan), elevation)


@register_format("gndnet")
def import_gndnet_sequence(root: str | Path, name: str, projection: SphericalProjection, grid: GridSpec,
                           limit: int | None = None) -> Sequence:
    """Sequence `name` of a GndNet set: the folder `<root>/<name>/` when it exists (one folder per sequence),
    else `root` itself; GndNet's files carry their own elevation grid, so `grid` is not used."""
    folder = Path(root) / name
    return load_gndnet_sequence(folder if folder.is_dir() else root, name, projection, limit)
