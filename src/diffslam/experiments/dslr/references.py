"""Tables 2 and A1's reference rows under DSLR's Chamfer protocol: what needs no learning, the oracles, and the
dynamic-removal methods a practitioner would use.

A dynamic-to-static translation is only informative if it beats what needs no learning: the dynamic scan itself
(`copy_input`: removing the dynamic objects must bring the scan closer to the static one than the copy is) and
the mean static training image for every frame (`mean_scan`). The oracles bound what a translator can reach:
`oracle_fill` replaces the dynamic pixels by the true static ones, `oracle_delete` drops them (a perfect
segmenter without inpainting). `dufomap` and `visibility` delete the points that DUFOMap or a range-image
visibility check label dynamic, with KISS-ICP's poses on the run's own dynamic scans
(`diffslam.experiments.dslr.removal`). All are evaluated by `chamfer_rows` on each dataset's test runs, in the
normalised units of the training data's scale (as a trained translator's), and come out as records with seed 0
(deterministic: n_seeds 1). No trained model is read.
"""

from __future__ import annotations

import pandas as pd
import torch

from diffslam.data.benchmark import open_set
from diffslam.experiments.dslr.evaluation import chamfer_rows, dynamic_regions
from diffslam.experiments.dslr.pipeline import dslr_splits, load_dslr_training
from diffslam.experiments.dslr.removal import METHODS, remove_dynamic
from diffslam.experiments.range_images.data import RangeSequences, build_range_sequences, load_sequences
from diffslam.metrics.references import copy_input, mean_scan, oracle_delete, oracle_fill
from diffslam.params import Params
from diffslam.results.records import RECORD_COLUMNS

REFERENCES = ("copy_input", "mean_scan", "oracle_fill", "oracle_delete", *METHODS)


def removal_predictor(method: str, data: RangeSequences, params: Params, dataset: str):
    """`predict(name, dynamic)` of `chamfer_rows` for a removal method: the run's dynamic images with the pixels
    that `method` labels dynamic set to no return."""

    def predict(name: str, dynamic: torch.Tensor) -> torch.Tensor:
        points = data.layout.to_xyz(dynamic).double().numpy()
        valid = (dynamic[:, 0] > 0).numpy()
        labels = remove_dynamic(method, points, valid, data.layout.projection, params.navigation,
                                params.dslr.removal, desc=f"{dataset}/{name} {method}")
        return oracle_delete(dynamic, torch.from_numpy(labels))

    return predict


def dslr_reference_records(params: Params) -> pd.DataFrame:
    """Records of Tables A1 (per test run) and 2 for every reference of REFERENCES on every DSLR dataset, seed 0."""
    pre = params.range_images.preprocess
    dslr = params.dslr
    rows = []
    for dataset in dslr.datasets:
        train = load_dslr_training(params, dataset)
        mean_image = mean_scan(train.static, 1)
        bench = open_set(params.data.root, dataset)
        _, test = dslr_splits(bench, dataset)
        sequences = load_sequences(bench, test, dslr.max_eval_frames)
        regions = dynamic_regions(sequences, pre.crop[dataset], dslr.max_eval_frames)
        data = build_range_sequences(sequences, bench.projection, pre.crop[dataset], pre, train.layout.scale_m,
                                     dslr.max_eval_frames)
        predictors = {
            "copy_input": lambda name, dynamic: copy_input(dynamic),
            "mean_scan": lambda name, dynamic, m=mean_image: m.expand(len(dynamic), -1, -1, -1),
            "oracle_fill": lambda name, dynamic, d=data, r=regions: oracle_fill(dynamic, d.sequence(name)[1], r[name]),
            "oracle_delete": lambda name, dynamic, r=regions: oracle_delete(dynamic, r[name]),
            **{method: removal_predictor(method, data, params, dataset) for method in METHODS},
        }
        for variant, predict in predictors.items():
            rows += chamfer_rows(data, regions, test, dataset, predict, variant, 0)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)
