"""DSLR evaluation: Chamfer distance of the translations per test run (Tables 2 and A1).

For every dataset, variant and seed: translate the first `dslr.max_eval_frames` dynamic scans of each test run
and compare each with its paired static scan by DSLR's Chamfer distance (normalised units; see
`diffslam.experiments.range_images.losses`). Table A1 holds the per-run means; Table 2 holds CARLA-64's mean over runs
09-14 ("avg_9_14"), ARD-16's run 3 and KITTI's sequence 08.

Beside the paper's `chamfer`, each row set has its two parts: `chamfer_dynamic`, the terms of the points in the
pixels that a dynamic object covers in the input (the pair's labels: where the dynamic and the static scan
differ), and `chamfer_static`, the terms of all other points. They add up to `chamfer`; the dynamic part is
what a translator exists to remove, the static part what it must not spoil.
"""

from __future__ import annotations

import logging
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from diffslam.config.runtime import RuntimeParams
from diffslam.data.benchmark import Sequence, open_set
from diffslam.data.frame import DYNAMIC
from diffslam.experiments.common.paths import VARIANTS, run_dir
from diffslam.experiments.dslr.config import DSLRParams
from diffslam.experiments.dslr.pipeline import dslr_splits, load_translator
from diffslam.experiments.dslr.removal import RemovalFailed
from diffslam.experiments.dslr.tables import TABLE2, TABLEA1
from diffslam.experiments.range_images.config import CropParams, PreprocessParams
from diffslam.experiments.range_images.data import RangeSequences, build_range_sequences, load_sequences
from diffslam.experiments.range_images.losses import chamfer_split_per_scan
from diffslam.results.records import RECORD_COLUMNS, write_results
from diffslam.train import resolve_device

log = logging.getLogger(__name__)
TABLE2_RUN = {"carla64": "avg_9_14"}
CHAMFER_METRICS = ("chamfer", "chamfer_dynamic", "chamfer_static")
PAPER_VARIANT = "dslr_paper"
"""The row of the paper's translator (`dslr.model.arch: paper`, baseline only), trained from the same stages
1-2 into `<models>/<dataset>/paper/seed<k>`: the floor of the paper's architecture beside the default's."""


@torch.no_grad()
def translate(model, dynamic: torch.Tensor, batch_size: int = 32) -> torch.Tensor:
    """DSLR's translation of (N, 2, h, w) dynamic images, in chunks on the model's device."""
    device = next(model.parameters()).device
    return torch.cat([model.translate(chunk.to(device)).to(dynamic.device) for chunk in dynamic.split(batch_size)])


@torch.no_grad()
def translate_with_mask(model, dynamic: torch.Tensor, batch_size: int = 32) -> tuple[torch.Tensor, torch.Tensor]:
    """`translate`'s (N, 2, h, w) images and the (N, h, w) bool pixels the translator rewrote (the rest are the
    input's), in chunks on the model's device."""
    device = next(model.parameters()).device
    parts = [model.translate_with_mask(chunk.to(device)) for chunk in dynamic.split(batch_size)]
    return (torch.cat([out.to(dynamic.device) for out, _ in parts]),
            torch.cat([mask.to(dynamic.device) for _, mask in parts]))


def evaluate_dslr_chamfer(dslr: DSLRParams, pre: PreprocessParams, runtime: RuntimeParams, root: str | Path,
                          models_root: str | Path) -> pd.DataFrame:
    """Per-seed records of Tables A1 (per test run) and 2 for every dataset of `dslr.datasets`, variant and seed,
    from the runs `<models_root>/<dataset>/<variant>/seed<k>/` (`models_root`: DSLR's models folder, e.g.
    models/dslr), and of the paper's translator (`dslr_paper`) from `<models_root>/<dataset>/paper/seed<k>/`; the
    data under `root` (`data.root`) preprocessed by `pre` (`range_images.preprocess`), on `runtime`'s device."""
    device = resolve_device(runtime)
    rows = []
    for dataset in dslr.datasets:
        bench = open_set(root, dataset)
        _, test = dslr_splits(bench, dataset)
        sequences = load_sequences(bench, test, dslr.max_eval_frames)
        regions = dynamic_regions(sequences, pre.crop[dataset], dslr.max_eval_frames)
        for variant, folder in (*((v, v) for v in VARIANTS), (PAPER_VARIANT, "paper")):
            for seed in dslr.seeds:
                model, meta = load_translator(run_dir(Path(models_root) / dataset, folder, seed), device)
                data = build_range_sequences(sequences, bench.projection, pre.crop[dataset],
                                             pre, meta["scale_m"], dslr.max_eval_frames)
                rows += chamfer_rows(data, regions, test, dataset, partial(_translate_run, model), variant, seed)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)


def _translate_run(model, name: str, dynamic: torch.Tensor) -> torch.Tensor:
    return translate(model, dynamic)


def dynamic_regions(sequences: list[tuple[str, Sequence]], crop: CropParams,
                    max_frames: int) -> dict[str, torch.Tensor]:
    """{name: (T, h, w) bool} the model-input pixels (`crop`) of each sequence's first `max_frames` frames that a
    dynamic object covers (label DYNAMIC): where its dynamic and static scans differ."""
    return {name: torch.from_numpy(np.ascontiguousarray(
        seq.labels[:max_frames, crop.row_start:crop.row_stop, :: crop.column_step] == DYNAMIC))
        for name, seq in sequences}


def chamfer_rows(data: RangeSequences, regions: dict[str, torch.Tensor], test: list[str], dataset: str, predict,
                 variant: str, seed: int) -> list[tuple]:
    """Records (KEY + seed + value) of Tables A1 (per test run) and 2 for one predictor of `dataset`, each metric
    of CHAMFER_METRICS: `predict(name, dynamic) -> static` translates run `name`'s (N, 2, h, w) dynamic images,
    `regions` (`dynamic_regions`) splits each Chamfer distance into its dynamic and static parts. A predictor
    that cannot run on a run (`RemovalFailed`) gives that run NaN values, and the reason is logged."""
    rows, per_run = [], {}
    for name in test:
        dynamic, static, _ = data.sequence(name)
        try:
            pred = predict(name, dynamic)
        except RemovalFailed as err:
            log.warning("dslr %s %s run %s: failed: %s", dataset, variant, name, err)
            per_run[name] = dict.fromkeys(CHAMFER_METRICS, float("nan"))
            rows += [("tableA1", dataset, name, metric, variant, seed, float("nan")) for metric in CHAMFER_METRICS]
            continue
        inside, outside = chamfer_split_per_scan(pred, static, data.layout, regions[name])
        per_run[name] = dict(zip(CHAMFER_METRICS, (float(np.mean(inside + outside)), float(np.mean(inside)),
                                                   float(np.mean(outside))), strict=True))
        rows += [("tableA1", dataset, name, metric, variant, seed, value) for metric, value in per_run[name].items()]
    run = TABLE2_RUN.get(dataset, test[0])
    rows += [("table2", dataset, run, metric, variant, seed, float(np.mean([v[metric] for v in per_run.values()])))
             for metric in CHAMFER_METRICS]
    log.info("dslr %s %s seed%d: Chamfer per run %s", dataset, variant, seed,
             {name: round(v["chamfer"], 4) for name, v in per_run.items()})
    return rows


def chamfer_json(records: pd.DataFrame) -> dict:
    """Metrics JSON of the Chamfer evaluation: per dataset, variant, seed and run."""
    out: dict = {"chamfer": "DSLR's: sum of squared nearest-neighbour distances both ways, normalised units, "
                            "mean over the scans of a run"}
    runs = records[(records["table"] == "tableA1") & (records["metric"] == "chamfer")]
    for (dataset, variant, seed), g in runs.groupby(["dataset", "variant", "seed"]):
        out.setdefault(dataset, {}).setdefault(variant, {})[f"seed{seed}"] = dict(zip(g["run"], g["value"],
                                                                                     strict=True))
    return out


def write_dslr_chamfer_tables(records: pd.DataFrame, tables_root: str | Path,
                              records_root: str | Path) -> dict[str, pd.DataFrame]:
    """tables/table2_dslr_chamfer.csv and tables/tableA1_dslr_chamfer_runs.csv with their per-seed records."""
    out = {}
    for spec in (TABLE2, TABLEA1):
        out[spec.name] = write_results(records[records["table"] == spec.name].reset_index(drop=True),
                                       Path(tables_root) / f"{spec.stem}.csv", Path(records_root) / f"{spec.stem}.csv",
                                       (spec,))
    return out
