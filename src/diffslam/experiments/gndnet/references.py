"""Table 1's reference rows: `constant_elevation` and `ransac_plane` under GndNet's own protocol.

A trained GndNet is only informative if it beats what needs no learning: the training split's mean
elevation in every cell, and the classical RANSAC ground plane of each scan
(`diffslam.metrics.references`). Both are scored by `evaluate_frames` / `summarise` on every frame of the test
split exactly as `evaluate_gndnet` scores a model, and come out as records (KEY + seed + value) with seed 0:
they are deterministic, so the table holds them with n_seeds 1. They depend on the data and the gndnet grid
only, not on any trained model, so their stage re-runs only when those change.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd
import torch

from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.gndnet.evaluation import METRICS, evaluate_frames, summarise
from diffslam.experiments.gndnet.frames import model_grid
from diffslam.experiments.gndnet.pipeline import TABLE_KEY, gndnet_splits, load_frames, open_gndnet_set
from diffslam.experiments.gndnet.tables import TABLE1
from diffslam.metrics.references import constant_elevation, ransac_plane
from diffslam.results.records import RECORD_COLUMNS

log = logging.getLogger(__name__)
REFERENCES = TABLE1.references


def gndnet_reference_records(gndnet: GndNetParams, root: str | Path) -> pd.DataFrame:
    """Records of Table 1 (MSE, mIoU, precision, recall, frames) for each reference predictor, seed 0, on
    `gndnet.dataset` under the data root `root` (`data.root`).

    The constant is the mean over the training frames GndNet itself trains on (every `gndnet.frame_step`-th
    scan of its training sequences, `gndnet_splits`: the held-out validation sequences excluded); everything
    runs on the CPU (no network is evaluated)."""
    device = torch.device("cpu")
    bset = open_gndnet_set(gndnet, root)
    train, _ = load_frames(bset, gndnet_splits(bset, gndnet)["train"], gndnet, gndnet.frame_step, device)
    spec = model_grid(gndnet.grid)
    shape = tuple(train[0].elevation.shape)
    constant = torch.from_numpy(constant_elevation([f.elevation.numpy() for f in train], shape))
    predictors = {
        "constant_elevation": lambda fs: constant.expand(len(fs), *shape),
        "ransac_plane": lambda fs: torch.stack([torch.from_numpy(ransac_plane(f.points.numpy(), spec)[0])
                                                for f in fs]),
    }
    per_frame: dict[str, list[pd.DataFrame]] = {name: [] for name in REFERENCES}
    for name in bset.split("test"):
        frames, _ = load_frames(bset, [name], gndnet, 1, device)
        for variant, predict in predictors.items():
            per_frame[variant].append(evaluate_frames(predict, frames, spec, gndnet.selection.tau))
    rows = []
    for variant, tables in per_frame.items():
        summary = summarise(pd.concat(tables, ignore_index=True))
        log.info("gndnet reference %s: %s", variant, summary)
        rows += [{**TABLE_KEY, "metric": m, "variant": variant, "seed": 0, "value": summary[m]}
                 for m in (*METRICS, "frames")]
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)
