"""DSLR evaluation: Chamfer distance of the translations per test run (Tables 2 and A1).

For every dataset, variant and seed: translate the first `dslr.max_eval_frames` dynamic scans of each test run
and compare each with its paired static scan by DSLR's Chamfer distance (normalised units; see
`diffslam.experiments.range_images.losses`). Table A1 holds the per-run means; Table 2 holds CARLA-64's mean over runs
09-14 ("avg_9_14"), ARD-16's run 3 and KITTI's sequence 08.
"""

from __future__ import annotations

import logging
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from diffslam.config import Params
from diffslam.data.benchmark import open_set
from diffslam.experiments.common.paths import VARIANTS, run_dir
from diffslam.experiments.dslr.pipeline import dslr_splits, load_translator
from diffslam.experiments.range_images.data import RangeSequences, build_range_sequences, load_sequences
from diffslam.experiments.range_images.losses import chamfer_per_scan
from diffslam.reports.tables import RECORD_COLUMNS, write_results
from diffslam.train import resolve_device

log = logging.getLogger(__name__)
TABLE2_RUN = {"carla64": "avg_9_14"}


@torch.no_grad()
def translate(model, dynamic: torch.Tensor, batch_size: int = 32) -> torch.Tensor:
    """DSLR's translation of (N, 2, h, w) dynamic images, in chunks on the model's device."""
    device = next(model.parameters()).device
    return torch.cat([model.translate(chunk.to(device)).to(dynamic.device) for chunk in dynamic.split(batch_size)])


def evaluate_dslr_chamfer(params: Params, models_root: str | Path) -> pd.DataFrame:
    """Per-seed records of Tables A1 (per test run) and 2 for every dataset, variant and seed, from the runs
    `<models_root>/<dataset>/<variant>/seed<k>/` (`models_root`: DSLR's models folder, e.g. models/dslr)."""
    pre = params.range_images.preprocess
    dslr = params.dslr
    device = resolve_device(params.runtime)
    rows = []
    for dataset in dslr.datasets:
        bench = open_set(params.data.root, dataset)
        _, test = dslr_splits(bench, dataset)
        sequences = load_sequences(bench, test, dslr.max_eval_frames)
        for variant in VARIANTS:
            for seed in dslr.seeds:
                model, meta = load_translator(run_dir(Path(models_root) / dataset, variant, seed), device)
                data = build_range_sequences(sequences, bench.projection, pre.crop[dataset],
                                             pre, meta["scale_m"], dslr.max_eval_frames)
                rows += chamfer_rows(data, test, dataset, partial(translate, model), variant, seed)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)


def chamfer_rows(data: RangeSequences, test: list[str], dataset: str, predict, variant: str,
                 seed: int) -> list[tuple]:
    """Records (KEY + seed + value) of Tables A1 (per test run) and 2 for one predictor of `dataset`:
    `predict(dynamic) -> static` translates a run's (N, 2, h, w) dynamic images."""
    rows, per_run = [], {}
    for name in test:
        dynamic, static, _ = data.sequence(name)
        per_run[name] = float(np.mean(chamfer_per_scan(predict(dynamic), static, data.layout)))
        rows.append(("tableA1", dataset, name, "chamfer", variant, seed, per_run[name]))
    summary = float(np.mean(list(per_run.values())))
    rows.append(("table2", dataset, TABLE2_RUN.get(dataset, test[0]), "chamfer", variant, seed, summary))
    log.info("dslr %s %s seed%d: Chamfer per run %s", dataset, variant, seed, per_run)
    return rows


def chamfer_json(records: pd.DataFrame) -> dict:
    """Metrics JSON of the Chamfer evaluation: per dataset, variant, seed and run."""
    out: dict = {"chamfer": "DSLR's: sum of squared nearest-neighbour distances both ways, normalised units, "
                            "mean over the scans of a run"}
    for (dataset, variant, seed), g in records[records["table"] == "tableA1"].groupby(["dataset", "variant", "seed"]):
        out.setdefault(dataset, {}).setdefault(variant, {})[f"seed{seed}"] = dict(zip(g["run"], g["value"],
                                                                                     strict=True))
    return out


def write_dslr_chamfer_tables(records: pd.DataFrame, tables_root: str | Path,
                              records_root: str | Path) -> dict[str, pd.DataFrame]:
    """tables/table2_dslr_chamfer.csv and tables/tableA1_dslr_chamfer_runs.csv with their per-seed records."""
    out = {}
    for table, stem in (("table2", "table2_dslr_chamfer"), ("tableA1", "tableA1_dslr_chamfer_runs")):
        out[table] = write_results(records[records["table"] == table].reset_index(drop=True),
                                   Path(tables_root) / f"{stem}.csv", Path(records_root) / f"{stem}.csv")
    return out
