"""The benchmark on disk: sets, splits, sequences, and the in-memory `Sequence` every consumer reads.

Layout under the root (params `data.root`, default `data/benchmark/`):

    <root>/<set>/<sequence>.npz   one file per sequence, written atomically
    <root>/<set>/meta.json        sensor, grid, splits, frame counts, generator params; written last

A set is valid only when its meta.json exists and every sequence it lists is present. Each npz holds
`range` (T, H, W) float32 metres (0 = no return) and `intensity` (T, H, W) uint8 (intensity * 255) for both
the dynamic (`dyn_`) and the static (`sta_`) scans, `labels` (T, H, W) int8, `poses` (T, 4, 4) float64 and
`elevation` (T, nx, ny) float32, and for simulated sets `dyn_rel_speed` (T, H, W) float16, the speed (m/s)
relative to the ego of the actor each dynamic return hit (NaN elsewhere). For simulated sets x, y, z are
rebuilt on loading as range times the pixel's ray direction (the set's beam model: the simulator casts exactly
those rays). Sets imported from real data
also store `dyn_xyz`, `sta_xyz` (T, H, W, 3) float32, since real points do not lie on the pixel rays.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from diffslam.atomic import atomic_path, write_json
from diffslam.data.frame import LidarFrame
from diffslam.data.grid import GridSpec
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError

FORMAT_VERSION = 1
NPZ_ERRORS = (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile)
"""What numpy raises for a missing, truncated or malformed .npz (pickled members are refused, never loaded)."""
FINITE_KEYS = ("dyn_range", "sta_range", "dyn_xyz", "sta_xyz")
"""Stored arrays that must be finite (poses and elevation are NaN where unknown)."""


@dataclass
class Sequence:
    """Consecutive 10 Hz sweeps of one sequence, numpy arrays.

    dynamic:   (T, H, W, 5) float32 x, y, z (m, sensor frame), range (m, 0 = no return), intensity [0, 1].
    static:    (T, H, W, 5) float32 the same poses' scans of the static scene only (paired data).
    labels:    (T, H, W) int8 labels of `dynamic` pixels: GROUND, STATIC, DYNAMIC, UNLABELLED (no return).
    poses:     (T, 4, 4) float64 sensor-to-world (NaN where the source has none).
    elevation: (T, nx, ny) float32 true terrain height per GndNet cell, metres in the sensor frame (NaN unknown).
    rel_speed: (T, H, W) float16 speed (m/s) relative to the ego of the actor under each DYNAMIC pixel (NaN
               elsewhere), or None where the source does not know it (real data).
    """

    name: str
    dynamic: np.ndarray
    static: np.ndarray
    labels: np.ndarray
    poses: np.ndarray
    elevation: np.ndarray
    rel_speed: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.dynamic)

    @property
    def valid(self) -> np.ndarray:
        """(T, H, W) bool: pixels of `dynamic` with a return."""
        return self.dynamic[..., 3] > 0

    @property
    def static_valid(self) -> np.ndarray:
        """(T, H, W) bool: pixels of `static` with a return."""
        return self.static[..., 3] > 0

    def frame(self, i: int) -> LidarFrame:
        """Sweep `i` as a `LidarFrame` (points: the dynamic image's returns, x, y, z, intensity)."""
        img = self.dynamic[i]
        valid = img[..., 3] > 0
        return LidarFrame(points=img[valid][:, [0, 1, 2, 4]].copy(), labels=self.labels[i][valid].copy(),
                          pose=self.poses[i], range_image=img, static_range_image=self.static[i],
                          label_image=self.labels[i], elevation=self.elevation[i], source=f"{self.name}/{i}")


def organise(ranges: np.ndarray, intensity: np.ndarray, projection: SphericalProjection) -> np.ndarray:
    """(T, H, W) ranges (m) and intensities -> (T, H, W, 5) float32 images; xyz along each pixel's ray."""
    dirs = projection.ray_directions(torch.zeros((), dtype=torch.float64)).numpy()
    out = np.empty((*ranges.shape, 5), np.float32)
    out[..., :3] = ranges[..., None] * dirs
    out[..., 3] = ranges
    out[..., 4] = intensity
    return out


def save_sequence(path: str | Path, seq: Sequence, store_xyz: bool = False) -> Path:
    """Write `seq` to `path` (.npz) atomically; `store_xyz` keeps the exact points (real data)."""
    def quantise(x: np.ndarray) -> np.ndarray:
        return np.clip(np.round(x * 255), 0, 255).astype(np.uint8)

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, dyn_range=seq.dynamic[..., 3].astype(np.float32), dyn_intensity=quantise(seq.dynamic[..., 4]),
                     sta_range=seq.static[..., 3].astype(np.float32), sta_intensity=quantise(seq.static[..., 4]),
                     labels=seq.labels.astype(np.int8), poses=seq.poses.astype(np.float64),
                     elevation=seq.elevation.astype(np.float32),
                     **({"dyn_rel_speed": seq.rel_speed.astype(np.float16)} if seq.rel_speed is not None else {}),
                     **({"dyn_xyz": seq.dynamic[..., :3], "sta_xyz": seq.static[..., :3]} if store_xyz else {}))
    return Path(path)


@dataclass(frozen=True)
class BenchmarkSet:
    """One prepared set: its folder, beam model, grid, splits and metadata."""

    path: Path
    name: str
    projection: SphericalProjection
    grid: GridSpec
    splits: dict[str, list[str]]
    frames: dict[str, int]
    meta: dict

    def split(self, name: str) -> list[str]:
        """Sequence names of split `name` (e.g. "train", "test", "slam")."""
        if name not in self.splits:
            raise DataError(f"{self.path}: set '{self.name}' has no split '{name}' (has {sorted(self.splits)})")
        return list(self.splits[name])

    def load_arrays(self, name: str) -> dict[str, np.ndarray]:
        """The raw stored arrays of sequence `name` (see the module docstring), without rebuilding xyz."""
        if name not in self.frames:
            raise DataError(f"{self.path}: set '{self.name}' has no sequence '{name}'")
        file = self.path / f"{name}.npz"
        try:
            with np.load(file, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except NPZ_ERRORS as err:
            raise DataError(f"{file}: cannot read sequence ({type(err).__name__}: {err})") from None
        h, w = self.projection.height, self.projection.width
        n = self.frames[name]
        shapes = {key: (n, h, w) for key in ("dyn_range", "dyn_intensity", "sta_range", "sta_intensity", "labels")}
        shapes.update(poses=(n, 4, 4), elevation=(n, None, None))  # a GndNet import keeps its files' grid
        shapes.update({key: (n, h, w, 3) for key in ("dyn_xyz", "sta_xyz") if key in arrays})
        shapes.update({"dyn_rel_speed": (n, h, w)} if "dyn_rel_speed" in arrays else {})
        for key, shape in shapes.items():
            got = arrays[key].shape if key in arrays else "missing"
            fits = got != "missing" and len(got) == len(shape)
            if not fits or any(s not in (None, g) for s, g in zip(shape, got, strict=True)):
                raise DataError(f"{file}: '{key}' is {got}, expected shape {shape}")
            if not np.issubdtype(arrays[key].dtype, np.number):
                raise DataError(f"{file}: '{key}' has dtype {arrays[key].dtype}, expected numbers")
        for key in FINITE_KEYS:
            if key in arrays and not np.isfinite(arrays[key]).all():
                raise DataError(f"{file}: '{key}' holds NaN or inf")
        return arrays

    def load_poses(self, name: str) -> np.ndarray:
        """(T, 4, 4) float64 sensor-to-world poses of sequence `name`, without reading its scans."""
        if name not in self.frames:
            raise DataError(f"{self.path}: set '{self.name}' has no sequence '{name}'")
        file = self.path / f"{name}.npz"
        try:
            with np.load(file, allow_pickle=False) as z:
                poses = z["poses"]
        except NPZ_ERRORS as err:
            raise DataError(f"{file}: cannot read poses ({type(err).__name__}: {err})") from None
        if poses.shape != (self.frames[name], 4, 4) or not np.issubdtype(poses.dtype, np.number):
            raise DataError(f"{file}: 'poses' is {poses.shape} {poses.dtype}, expected ({self.frames[name]}, 4, 4)")
        return poses

    def load(self, name: str, max_frames: int | None = None) -> Sequence:
        """Read sequence `name` of this set, its first `max_frames` frames only if given (the others are not
        expanded into memory)."""
        arrays = self.load_arrays(name)
        keep = slice(0, max_frames)
        images = []
        for prefix in ("dyn", "sta"):
            img = organise(arrays[f"{prefix}_range"][keep], arrays[f"{prefix}_intensity"][keep] / np.float32(255),
                           self.projection)
            if f"{prefix}_xyz" in arrays:
                img[..., :3] = arrays[f"{prefix}_xyz"][keep]
            images.append(img)
        speed = arrays.get("dyn_rel_speed")
        return Sequence(name=name, dynamic=images[0], static=images[1], labels=arrays["labels"][keep],
                        poses=arrays["poses"][keep], elevation=arrays["elevation"][keep],
                        rel_speed=None if speed is None else speed[keep])


def write_meta(set_dir: str | Path, meta: dict) -> Path:
    """Write a set's meta.json (last, once every sequence file exists)."""
    return write_json(Path(set_dir) / "meta.json", {"format_version": FORMAT_VERSION, **meta})


def open_set(root: str | Path, set_name: str) -> BenchmarkSet:
    """Open prepared set `set_name` under `root`; `DataError` if it is absent or incomplete."""
    path = Path(root) / set_name
    meta_file = path / "meta.json"
    if not meta_file.is_file():
        raise DataError(f"{meta_file}: no such file; build the set with `diffslam prepare`")
    try:
        meta = json.loads(meta_file.read_text())
        sensor, grid = meta["sensor"], meta["grid"]
        projection = SphericalProjection(tuple(sensor["elevation_deg"]), int(sensor["width"]))
        splits = {k: list(v) for k, v in meta["splits"].items()}
        frames = {k: int(v) for k, v in meta["frames"].items()}
        grid_spec = GridSpec(**grid)
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError, ValueError, AttributeError) as err:
        raise DataError(f"{meta_file}: malformed set metadata ({err!r})") from None
    missing = [n for n in frames if not (path / f"{n}.npz").is_file()]
    if missing:
        raise DataError(f"{path}: incomplete set, sequence files missing: {missing}")
    return BenchmarkSet(path, set_name, projection, grid_spec, splits, frames, meta)


__all__ = ["BenchmarkSet", "Sequence", "open_set", "organise", "save_sequence", "write_meta"]
