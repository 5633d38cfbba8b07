"""KITTI odometry / SemanticKITTI sequences: velodyne `.bin` scans, `.label` files, `poses.txt` + `calib.txt`.

Layout (either works as `root`): `root/sequences/<seq>/{velodyne/*.bin, labels/*.label, poses.txt, calib.txt}`
(SemanticKITTI) or `root/<seq>/...`; KITTI odometry's `root/poses/<seq>.txt` is found as well. Poses are given
for the left camera; `calib.txt`'s `Tr` (velodyne to camera) brings them into the velodyne frame:
`T_velo = inv(Tr) @ T_cam @ Tr`.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np

from diffslam.data.benchmark import Sequence
from diffslam.data.elevation import ground_elevation
from diffslam.data.formats import register_format
from diffslam.data.frame import DYNAMIC, GROUND, STATIC, UNLABELLED, LidarFrame
from diffslam.data.grid import GridSpec
from diffslam.data.organise import to_range_image
from diffslam.data.projection import SphericalProjection
from diffslam.data.scan_io import read_bin
from diffslam.data.validate import check_finite, require_dir, require_file
from diffslam.errors import DataError

GROUND_CLASSES = (40, 44, 48, 49, 60, 72)
"""SemanticKITTI ground classes: road, parking, sidewalk, other-ground, lane-marking, terrain (as GndNet)."""
UNLABELLED_CLASSES = (0, 1)
"""unlabeled, outlier."""
MOVING_MIN = 252
"""SemanticKITTI's moving-object classes are 252..259."""


def read_label(path: str | Path, n_points: int | None = None) -> np.ndarray:
    """(N,) int64 semantic classes (label & 0xFFFF) of a `.label` file (uint32 per point)."""
    path = require_file(path, "label file")
    size = path.stat().st_size
    if size % 4:
        raise DataError(f"{path}: truncated .label file ({size} bytes is not a multiple of 4)")
    semantic = (np.fromfile(path, dtype=np.uint32) & 0xFFFF).astype(np.int64)
    if n_points is not None and len(semantic) != n_points:
        raise DataError(f"{path}: {len(semantic)} labels for a scan of {n_points} points")
    return semantic


def to_frame_labels(semantic: np.ndarray) -> np.ndarray:
    """(N,) int8 GROUND/STATIC/DYNAMIC/UNLABELLED from SemanticKITTI classes (moving objects are DYNAMIC)."""
    out = np.full(len(semantic), STATIC, np.int8)
    out[np.isin(semantic, GROUND_CLASSES)] = GROUND
    out[semantic >= MOVING_MIN] = DYNAMIC
    out[np.isin(semantic, UNLABELLED_CLASSES)] = UNLABELLED
    return out


def _text(path: Path) -> str:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: not a readable text file ({err})") from None


def read_calib_tr(path: str | Path) -> np.ndarray:
    """(4, 4) velodyne-to-camera transform `Tr` from a KITTI `calib.txt`."""
    path = require_file(path, "calibration file")
    for number, line in enumerate(_text(path).splitlines(), start=1):
        key, _, values = line.partition(":")
        if key.strip() == "Tr":
            try:
                numbers = np.array(values.split(), dtype=float)
            except ValueError:
                raise DataError(f"{path}: line {number}: Tr holds something other than numbers") from None
            if numbers.size != 12:
                raise DataError(f"{path}: Tr has {numbers.size} numbers, expected 12")
            check_finite(numbers, path, "Tr")
            tr = np.eye(4)
            tr[:3] = numbers.reshape(3, 4)
            return tr
    raise DataError(f"{path}: no 'Tr:' line")


def read_poses(poses_path: str | Path, calib_path: str | Path) -> np.ndarray:
    """(T, 4, 4) velodyne-to-world poses from KITTI camera poses (3 x 4 row-major per line) and `Tr`."""
    poses_path = require_file(poses_path, "poses file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # numpy's "input contained no data": refused below
            rows = np.loadtxt(io.StringIO(_text(poses_path)), ndmin=2)
    except ValueError as err:
        raise DataError(f"{poses_path}: not a table of numbers ({err})") from None
    if rows.size == 0:
        raise DataError(f"{poses_path}: no poses")
    if rows.shape[1] != 12:
        raise DataError(f"{poses_path}: {rows.shape[1]} numbers per line, expected 12")
    check_finite(rows, poses_path, "poses")
    cam = np.tile(np.eye(4), (len(rows), 1, 1))
    cam[:, :3] = rows.reshape(-1, 3, 4)
    tr = read_calib_tr(calib_path)
    return np.linalg.inv(tr) @ cam @ tr


def sequence_dir(root: str | Path, name: str) -> Path:
    """The folder of sequence `name` under a KITTI/SemanticKITTI `root`."""
    root = Path(root)
    for candidate in (root / "sequences" / name, root / name):
        if (candidate / "velodyne").is_dir():
            return candidate
    raise DataError(f"{root}: no sequence '{name}' (looked for sequences/{name}/velodyne and {name}/velodyne)")


def _poses_file(root: Path, seq_dir: Path, name: str) -> Path | None:
    for candidate in (seq_dir / "poses.txt", root / "poses" / f"{name}.txt"):
        if candidate.is_file():
            return candidate
    return None


def load_kitti_frames(root: str | Path, name: str, limit: int | None = None) -> list[LidarFrame]:
    """The first `limit` (all if None) scans of a sequence as frames with points, labels (where `labels/`
    exists) and poses (where poses and calib.txt exist)."""
    seq_dir = sequence_dir(root, name)
    scans = sorted(require_dir(seq_dir / "velodyne").glob("*.bin"))[:limit]
    if not scans:
        raise DataError(f"{seq_dir / 'velodyne'}: no .bin scans")
    poses_file = _poses_file(Path(root), seq_dir, name)
    poses = read_poses(poses_file, seq_dir / "calib.txt") if poses_file else None
    if poses is not None and len(poses) < len(scans):
        raise DataError(f"{poses_file}: {len(poses)} poses for {len(scans)} scans")
    frames = []
    for i, scan in enumerate(scans):
        points = read_bin(scan)
        label_file = seq_dir / "labels" / f"{scan.stem}.label"
        labels = to_frame_labels(read_label(label_file, len(points))) if label_file.is_file() else None
        frames.append(LidarFrame(points=points, labels=labels, pose=None if poses is None else poses[i],
                                 source=str(scan)))
    return frames


@register_format("kitti")
def load_kitti_sequence(root: str | Path, name: str, projection: SphericalProjection, grid: GridSpec,
                        limit: int | None = None) -> Sequence:
    """A KITTI sequence organised into range images of `projection`.

    SemanticKITTI has no static-only twin scans: `static` is the scan without its moving (DYNAMIC) points.
    `elevation` comes from the labelled ground points (`diffslam.data.elevation`), NaN without labels.
    Poses are NaN where the sequence has none.
    """
    frames = load_kitti_frames(root, name, limit)
    h, w = projection.height, projection.width
    dyn = np.zeros((len(frames), h, w, 5), np.float32)
    lab = np.full((len(frames), h, w), UNLABELLED, np.int8)
    elev = np.full((len(frames), *grid.shape), np.nan, np.float32)
    poses = np.full((len(frames), 4, 4), np.nan)
    for i, f in enumerate(frames):
        dyn[i], lab[i] = to_range_image(f.points, projection, f.labels)
        if f.labels is not None:
            elev[i] = ground_elevation(f.points, f.labels == GROUND, grid)
        if f.pose is not None:
            poses[i] = f.pose
    static = np.where((lab == DYNAMIC)[..., None], np.float32(0), dyn)
    return Sequence(name, dyn, static, lab, poses, elev)
