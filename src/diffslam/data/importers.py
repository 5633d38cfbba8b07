"""Importing a set's sequences from real data in its published format (params `data.<set>.source`; the formats
are `diffslam.data.formats`)."""

from __future__ import annotations

from pathlib import Path

from diffslam.config.data import SetParams
from diffslam.data.benchmark import Sequence
from diffslam.data.formats import importer_of
from diffslam.data.grid import GridSpec
from diffslam.data.sim.lidar import projection_of


def import_sequence(sp: SetParams, split: str, name: str, grid: GridSpec, set_name: str = "<set>") -> Sequence:
    """Sequence `name` of split `split` read from `sp.split_paths[split]` (or `sp.path`) in format `sp.source`,
    organised into range images of the set's sensor; at most `sp.frames[split]` frames (0 = all). `set_name`
    names the set in the error of an unknown source."""
    importer = importer_of(sp.source, f"data.{set_name}.source")
    root = Path(sp.split_paths.get(split, sp.path))
    return importer(root, name, projection_of(sp.sensor), grid, sp.frames[split] or None)
