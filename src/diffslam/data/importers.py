"""Importing a set's sequences from real data in its published format (params `data.<set>.source`)."""

from __future__ import annotations

from pathlib import Path

from diffslam.config.data import SetParams
from diffslam.data.benchmark import Sequence
from diffslam.data.dslr_format import load_dslr_block
from diffslam.data.gndnet_format import load_gndnet_sequence
from diffslam.data.grid import GridSpec
from diffslam.data.kitti import load_kitti_sequence
from diffslam.data.sim.lidar import projection_of
from diffslam.errors import DataError


def import_sequence(sp: SetParams, split: str, name: str, grid: GridSpec) -> Sequence:
    """Sequence `name` of split `split` read from `sp.split_paths[split]` (or `sp.path`) in format `sp.source`,
    organised into range images of the set's sensor; at most `sp.frames[split]` frames (0 = all).

    GndNet folders: `<path>/<name>/` when it exists (one folder per sequence), else `<path>` itself."""
    root = Path(sp.split_paths.get(split, sp.path))
    limit = sp.frames[split] or None
    projection = projection_of(sp.sensor)
    if sp.source == "kitti":
        return load_kitti_sequence(root, name, projection, grid, limit)
    if sp.source == "dslr":
        return load_dslr_block(root, name, projection, grid, limit)
    if sp.source == "gndnet":
        return load_gndnet_sequence(root / name if (root / name).is_dir() else root, name, projection, limit)
    raise DataError(f"unknown data source '{sp.source}'")
