"""Tables 2 and A1's reference rows: `copy_input` and `mean_scan` under DSLR's Chamfer protocol.

A dynamic-to-static translation is only informative if it beats what needs no learning (issue 11): the dynamic
scan itself (what translating is for: removing the dynamic objects must bring the scan closer to the static
one than the copy is), and the mean static training image for every frame (`diffslam.metrics.references`).
Both are evaluated by `chamfer_rows` on each dataset's test runs, in the normalised units of the training
data's scale (as a trained translator's), and come out as records with seed 0 (deterministic: n_seeds 1).
No trained model is read.
"""

from __future__ import annotations

import pandas as pd

from diffslam.config import Params
from diffslam.data.benchmark import open_set
from diffslam.experiments.dslr.evaluation import chamfer_rows
from diffslam.experiments.dslr.pipeline import dslr_splits, load_dslr_training
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.metrics.references import copy_input, mean_scan
from diffslam.reports.tables import RECORD_COLUMNS

REFERENCES = ("copy_input", "mean_scan")


def dslr_reference_records(params: Params) -> pd.DataFrame:
    """Records of Tables A1 (per test run) and 2 for `copy_input` and `mean_scan` on every DSLR dataset, seed 0."""
    pre = params.range_images.preprocess
    dslr = params.dslr
    rows = []
    for dataset in dslr.datasets:
        train = load_dslr_training(params, dataset)
        mean_image = mean_scan(train.static, 1)
        bench = open_set(params.data.root, dataset)
        _, test = dslr_splits(bench, dataset)
        data = build_range_sequences(load_sequences(bench, test, dslr.max_eval_frames), bench.projection,
                                     pre.crop[dataset], pre, train.layout.scale_m, dslr.max_eval_frames)
        predictors = {"copy_input": copy_input,
                      "mean_scan": lambda dynamic, m=mean_image: m.expand(len(dynamic), -1, -1, -1)}
        for variant, predict in predictors.items():
            rows += chamfer_rows(data, test, dataset, predict, variant, 0)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)
