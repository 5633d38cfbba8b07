"""Tiny trained baselines of the three models on tiny prepared sets, for the SLAM-branch check's tests: AE_lidar
and DSLR on the box street (`helpers.range_data`, as `carla64`), GndNet on the sloped corridor
(`helpers.gndnet_data`, as `kitti`), a few epochs each."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from helpers.gndnet_data import GRID, PROJECTION, tiny_sequence
from helpers.range_data import make_set, small_params

from diffslam.data.benchmark import Sequence, save_sequence, write_meta
from diffslam.experiments.catalogue import Params

GNDNET = {"grid": {"x_min": -8, "x_max": 8, "y_min": -8, "y_max": 8, "z_min": -4, "z_max": 3}, "seeds": [0],
          "frame_step": 1, "val_sequences": ["03"], "model": {"pillar_channels": 4, "widths": [4, 8]},
          "slam": {"window": 3, "row_stride": 1, "col_stride": 2},
          "training": {"epochs": 3, "warmup_epochs": 1, "slam_every": 1, "batch_size": 2}}
TRAINED_ICP_ITERATIONS = 3
"""`slam.icp.iterations` of the params the tiny models are trained with (GndNet's run folder keeps it)."""


@dataclass
class TinyRuns:
    """The params file and dict the runs were trained with, and each model's run folder."""

    params_path: Path
    params: Params
    runs: dict[str, Path]


def write_gndnet_set(root: Path, frames: int = 6) -> None:
    """A `kitti` set of tiny GndNet sequences (train 00, 02, 03; test 01) under `root`."""
    names = {"train": ["00", "02", "03"], "test": ["01"]}
    for i, name in enumerate(names["train"] + names["test"]):
        seq = tiny_sequence(name, frames=frames, seed=i)
        save_sequence(root / "kitti" / f"{name}.npz", Sequence(name, seq.dynamic, seq.dynamic, seq.labels, seq.poses,
                                                               seq.elevation))
    write_meta(root / "kitti", {"source": "synthetic", "sensor": {"elevation_deg": list(PROJECTION.elevation_deg),
                                                                 "width": PROJECTION.width},
                                "grid": {"x_min": GRID.x_min, "x_max": GRID.x_max, "y_min": GRID.y_min,
                                         "y_max": GRID.y_max, "cell": GRID.cell},
                                "splits": names, "frames": dict.fromkeys(names["train"] + names["test"], frames)})


@pytest.fixture(scope="session")
def tiny_runs(tmp_path_factory) -> TinyRuns:
    from diffslam.experiments.ae.pipeline import train_autoencoder
    from diffslam.experiments.dslr.pipeline import pretrain, train_adversarial
    from diffslam.experiments.gndnet.pipeline import train_gndnet

    root = tmp_path_factory.mktemp("slam_branch")
    make_set(root / "data", "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09", "10"], "slam": ["0"]})
    write_gndnet_set(root / "data")
    raw = {**small_params(root / "data"), "gndnet": GNDNET, "slam": {"icp": {"iterations": TRAINED_ICP_ITERATIONS}}}
    params = Params.model_validate(raw)
    path = root / "params.yaml"
    path.write_text(yaml.safe_dump(raw))
    models = root / "models"
    train_autoencoder(params.ae, params.range_images, params.slam, params.runtime, params.data.root, "baseline", 0,
                      models / "ae", root / "ae.csv")
    sections = (params.dslr, params.range_images, params.slam, params.runtime, params.data.root)
    pretrain(*sections, "carla64", 0, models / "dslr_pretrain", root / "pretrain.csv")
    train_adversarial(*sections, "carla64", "baseline", 0, models / "dslr_pretrain", models / "dslr",
                      root / "dslr.csv")
    train_gndnet(params.gndnet, params.slam, params.runtime, params.data.root, "baseline", 0, models / "gndnet",
                 curves_path=root / "gndnet.csv")
    return TinyRuns(path, params, {"ae": models / "ae", "dslr": models / "dslr", "gndnet": models / "gndnet"})
