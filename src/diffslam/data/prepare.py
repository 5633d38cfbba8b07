"""Building the benchmark described by params `data`: simulate (or import) each set into `root/<set>/`.

A set's meta.json is removed before its sequences are (re)written and written again last, so a killed
`prepare` leaves a set that `open_set` refuses rather than one that looks complete.
"""

from __future__ import annotations

import logging
import zlib
from pathlib import Path

import numpy as np

from diffslam.config.data import SET_NAMES, DataParams, SetParams
from diffslam.data.benchmark import Sequence, save_sequence, write_meta
from diffslam.data.grid import GridSpec
from diffslam.data.importers import import_sequence
from diffslam.data.sim.lidar import projection_of
from diffslam.data.sim.world import simulate_sequence

log = logging.getLogger(__name__)


def sequence_rng(seed: int, set_name: str, sequence: str) -> np.random.Generator:
    """The generator of one synthetic sequence: a function of the global seed, the set and the sequence name."""
    return np.random.default_rng([seed, zlib.crc32(set_name.encode()), zlib.crc32(sequence.encode())])


def _synthetic(data: DataParams, set_name: str, sp: SetParams, split: str, name: str) -> Sequence:
    sim = simulate_sequence(data, sp.sensor, sp.frames[split], sequence_rng(data.seed, set_name, name),
                            desc=f"{set_name}/{name}")
    return Sequence(name, sim.dynamic, sim.static, sim.labels, sim.poses, sim.elevation)


def _meta(data: DataParams, set_name: str, sp: SetParams, frames: dict[str, int]) -> dict:
    proj = projection_of(sp.sensor)
    return {
        "set": set_name,
        "source": sp.source,
        "sensor": {"elevation_deg": list(proj.elevation_deg), "width": proj.width, **sp.sensor.model_dump()},
        "grid": data.grid.model_dump(),
        "splits": sp.splits,
        "frames": frames,
        "rate_hz": data.ego.rate_hz,
        "generator": {"seed": data.seed, "terrain": data.terrain.model_dump(), "scene": data.scene.model_dump(),
                      "ego": data.ego.model_dump()} if sp.source == "synthetic" else {"path": sp.path},
    }


def prepare_set(data: DataParams, set_name: str) -> Path:
    """Build one set under `data.root`; returns its folder."""
    sp = data.set_params(set_name)
    set_dir = Path(data.root) / set_name
    set_dir.mkdir(parents=True, exist_ok=True)
    (set_dir / "meta.json").unlink(missing_ok=True)
    frames: dict[str, int] = {}
    for split, names in sp.splits.items():
        for name in names:
            if name in frames:
                continue
            if sp.source == "synthetic":
                seq = _synthetic(data, set_name, sp, split, name)
            else:
                seq = import_sequence(sp, split, name, GridSpec(**data.grid.model_dump()))
            save_sequence(set_dir / f"{name}.npz", seq, store_xyz=sp.source != "synthetic")
            frames[name] = len(seq)
            log.info("wrote %s (%d frames)", set_dir / f"{name}.npz", len(seq))
    write_meta(set_dir, _meta(data, set_name, sp, frames))
    log.info("wrote %s", set_dir / "meta.json")
    return set_dir


def prepare(data: DataParams, sets: tuple[str, ...] = SET_NAMES) -> list[Path]:
    """Build every set of `sets` (all three by default)."""
    return [prepare_set(data, name) for name in sets]
