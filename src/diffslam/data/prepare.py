"""Building the benchmark described by params `data`: simulate (or import) each set into `root/<set>/`.

A set is built in a hidden folder beside the old one (`root/.<set>.building.<unique>`, its own for each run), its
meta.json written last, and swapped in only when complete: a failed or killed `prepare` (a missing source, a
corrupt file, an interrupt) leaves the previous set as it was. Runs on one root hold its lock
(`diffslam.filelock`): a second `prepare` waits for the first, saying who holds the root, instead of both
rebuilding the same folders. Imported sets' source folders are checked before anything is simulated, and
refused when they lie in a folder `prepare` replaces (`root/<set>`, or its build and aside folders): the old set
is deleted once the new one is in place, and the user's data with it.

A set folder that is a symbolic link (`root/kitti -> /bigdisk/kitti`) is written through: the set is built beside
the link's target and swapped in there, the link kept. New folders follow the umask (`mkdtemp` makes them
owner-only), so a group that shares the benchmark can read it.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
import zlib
from contextlib import AbstractContextManager
from pathlib import Path

import numpy as np

from diffslam.atomic import output_error
from diffslam.config.data import SET_NAMES, DataParams, SetParams
from diffslam.data.benchmark import Sequence, save_sequence, write_meta
from diffslam.data.formats import SYNTHETIC, importer_of
from diffslam.data.grid import GridSpec
from diffslam.data.importers import import_sequence
from diffslam.data.sim.lidar import projection_of
from diffslam.data.sim.world import simulate_sequence
from diffslam.data.validate import require_dir
from diffslam.errors import ParamsError
from diffslam.filelock import output_lock
from diffslam.workers import forked_map

log = logging.getLogger(__name__)


def sequence_rng(seed: int, set_name: str, sequence: str) -> np.random.Generator:
    """The generator of one synthetic sequence: a function of the global seed, the set and the sequence name."""
    return np.random.default_rng([seed, zlib.crc32(set_name.encode()), zlib.crc32(sequence.encode())])


def _synthetic(data: DataParams, set_name: str, sp: SetParams, split: str, name: str) -> Sequence:
    world = data.model_copy(update={"scene": data.scene_of(set_name)})
    sim = simulate_sequence(world, sp.sensor, sp.frames[split], sequence_rng(data.seed, set_name, name),
                            desc=f"{set_name}/{name}")
    return Sequence(name, sim.dynamic, sim.static, sim.labels, sim.poses, sim.elevation, sim.rel_speed)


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
        "generator": {"seed": data.seed, "terrain": data.terrain.model_dump(),
                      "scene": data.scene_of(set_name).model_dump(),
                      "ego": data.ego.model_dump()} if sp.source == "synthetic" else {"path": sp.path},
    }


def set_folder(root: str | Path, set_name: str) -> Path:
    """Where set `set_name` is written: `root/<set>`, or the target of that path when it is a symbolic link."""
    path = Path(root) / set_name
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _replaced_folders(root: str | Path) -> list[Path]:
    """Every folder `prepare` may delete under `root`: each set's folder, its aside copy and its build folders."""
    out = []
    for name in SET_NAMES:
        folder = set_folder(root, name).resolve()
        out += [folder, _aside(folder), *folder.parent.glob(f".{name}.building*")]
    return out


def check_source(set_name: str, sp: SetParams, root: str | Path | None = None) -> None:
    """`ParamsError` naming the key when an imported set's format is unknown (`diffslam.data.formats`);
    `DataError` naming the key and folder when its source folder is missing; `ParamsError` when it is, or lies
    inside, a folder that `prepare` replaces under `root` (its data would be deleted)."""
    if sp.source == SYNTHETIC:
        return
    importer_of(sp.source, f"data.{set_name}.source")
    replaced = _replaced_folders(root) if root is not None else []
    for split in sp.splits:
        folder = sp.split_paths.get(split, sp.path)
        key = f"data.{set_name}.split_paths.{split}" if split in sp.split_paths else f"data.{set_name}.path"
        require_dir(folder, f"folder of {sp.source} data ({key}, source '{sp.source}')")
        resolved = Path(folder).resolve()
        for output in replaced:
            if resolved == output or output in resolved.parents:
                raise ParamsError(f"{key}: {folder} lies in {output}, a folder that prepare replaces (data.root "
                                  f"{root}); keep the source data outside the benchmark's set folders")


def _aside(set_dir: Path) -> Path:
    return set_dir.with_name(f".{set_dir.name}.old")


def _swap_in(build_dir: Path, set_dir: Path) -> None:
    """Replace `set_dir` by the complete `build_dir` (the old set is moved aside, then removed)."""
    old = _aside(set_dir)
    shutil.rmtree(old, ignore_errors=True)
    if set_dir.exists():
        os.replace(set_dir, old)
    os.replace(build_dir, set_dir)
    shutil.rmtree(old, ignore_errors=True)


def root_lock(data: DataParams) -> AbstractContextManager[Path]:
    """The lock of `data.root` (`diffslam.filelock`); `ParamsError` naming the key when the root is a file."""
    if Path(data.root).exists() and not Path(data.root).is_dir():
        raise ParamsError(f"data.root: {data.root} is a file, not a folder for the benchmark")
    return output_lock(data.root)


def prepare_set(data: DataParams, set_name: str, workers: int = 1) -> Path:
    """Build one set under `data.root`, beside the existing one, and swap it in when complete; returns its folder.
    `workers`: sequences built at once (`diffslam.workers.forked_map`; each sequence has its own seeded
    generator, so the bytes do not depend on it)."""
    sp = data.set_params(set_name)
    check_source(set_name, sp, data.root)
    with root_lock(data):
        return _build_set(data, set_name, sp, workers)


def _umask() -> int:
    """The process's umask (read by setting it, then restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _build_set(data: DataParams, set_name: str, sp: SetParams, workers: int) -> Path:
    set_dir = set_folder(data.root, set_name)
    if not set_dir.parent.is_dir():
        raise ParamsError(f"data.root: {Path(data.root) / set_name} links to {set_dir}, whose folder "
                          f"{set_dir.parent} does not exist")
    if _aside(set_dir).is_dir() and not set_dir.exists():  # a swap killed between its two renames
        os.replace(_aside(set_dir), set_dir)
    for stale in set_dir.parent.glob(f".{set_name}.building*"):  # of killed runs: the root's lock is ours
        shutil.rmtree(stale, ignore_errors=True)
    try:
        build_dir = Path(tempfile.mkdtemp(prefix=f".{set_name}.building.", dir=set_dir.parent))
        os.chmod(build_dir, 0o777 & ~_umask())  # mkdtemp's folder is owner-only
    except OSError as err:
        raise output_error(set_dir, err) from None
    try:
        first_split = {}
        for split, names in sp.splits.items():
            for name in names:
                first_split.setdefault(name, split)

        def build(name: str) -> int:
            split = first_split[name]
            if sp.source == "synthetic":
                seq = _synthetic(data, set_name, sp, split, name)
            else:
                seq = import_sequence(sp, split, name, GridSpec(**data.grid.model_dump()), set_name)
            save_sequence(build_dir / f"{name}.npz", seq, store_xyz=sp.source != "synthetic")
            log.info("built %s (%d frames)", set_dir / f"{name}.npz", len(seq))
            return len(seq)

        names = list(first_split)
        frames = dict(zip(names, forked_map(build, names, workers), strict=True))
        write_meta(build_dir, _meta(data, set_name, sp, frames))
    except BaseException:
        shutil.rmtree(build_dir, ignore_errors=True)
        raise
    _swap_in(build_dir, set_dir)
    log.info("wrote %s", set_dir)
    return set_dir


def prepare(data: DataParams, sets: tuple[str, ...] = SET_NAMES, workers: int = 1) -> list[Path]:
    """Build every set of `sets` (all three by default), `workers` sequences at once; every imported set's
    source is checked first."""
    for name in sets:
        check_source(name, data.set_params(name), data.root)
    with root_lock(data):
        return [prepare_set(data, name, workers) for name in sets]
