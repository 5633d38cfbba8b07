"""Tables 2 and A1's reference rows under DSLR's Chamfer protocol: what needs no learning, the oracles, and the
dynamic-removal methods a practitioner would use.

A dynamic-to-static translation is only informative if it beats what needs no learning: the dynamic scan itself
(`copy_input`: removing the dynamic objects must bring the scan closer to the static one than the copy is) and
the mean static training image for every frame (`mean_scan`). The oracles bound what a translator can reach:
`oracle_fill` replaces the dynamic pixels by the true static ones, `oracle_delete` drops them (a perfect
segmenter without inpainting). `dufomap` and `visibility` delete the points that DUFOMap or a range-image
visibility check label dynamic, with the poses of an odometry (`navigation.removal_poses`) on the run's own
dynamic scans (`diffslam.experiments.dslr.removal`); the maps, the poses and the labels see the scans' real returns
only, never the hole fill's copies (`range_images.preprocess.real_returns`), while the Chamfer distance compares
the hole-filled images, as DSLR's protocol does for every row of the table. All are evaluated by `chamfer_rows`
on each dataset's test runs, in the normalised units of the training data's scale (as a trained translator's),
and come out as records with seed 0
(deterministic: n_seeds 1). No trained model is read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import torch

from diffslam.data.benchmark import open_set
from diffslam.experiments.dslr.config import DSLRParams, NavigationParams, RemovalParams
from diffslam.experiments.dslr.evaluation import chamfer_rows, dynamic_regions
from diffslam.experiments.dslr.pipeline import dslr_splits, load_dslr_training
from diffslam.experiments.dslr.removal import METHODS, remove_dynamic
from diffslam.experiments.range_images.config import PreprocessParams
from diffslam.experiments.range_images.data import RangeSequences, build_range_sequences, load_sequences
from diffslam.experiments.range_images.preprocess import real_returns
from diffslam.metrics.references import copy_input, mean_scan, oracle_delete, oracle_fill
from diffslam.results.records import RECORD_COLUMNS

REFERENCES = ("copy_input", "mean_scan", "oracle_fill", "oracle_delete", *METHODS)


def removal_predictor(method: str, data: RangeSequences, returns: dict[str, np.ndarray], nav: NavigationParams,
                      removal: RemovalParams, dataset: str):
    """`predict(name, dynamic)` of `chamfer_rows` for a removal method: the run's dynamic images with the pixels
    that `method` labels dynamic set to no return. `returns` holds each run's (T, h, w) bool real returns
    (`preprocess.real_returns`), the only pixels the method sees; `nav` (the `navigation` section) configures the
    odometry whose poses the methods use, `removal` (`dslr.removal`) the methods."""

    def predict(name: str, dynamic: torch.Tensor) -> torch.Tensor:
        points = data.layout.to_xyz(dynamic).double().numpy()
        valid = returns[name]
        labels = remove_dynamic(method, points, valid, data.layout.projection, nav, removal,
                                desc=f"{dataset}/{name} {method}")
        return oracle_delete(dynamic, torch.from_numpy(labels))

    return predict


def dslr_reference_records(dslr: DSLRParams, pre: PreprocessParams, nav: NavigationParams,
                           root: str | Path) -> pd.DataFrame:
    """Records of Tables A1 (per test run) and 2 for every reference of REFERENCES on every dataset of
    `dslr.datasets`, seed 0: the data under `root` (`data.root`) preprocessed by `pre` (`range_images.preprocess`),
    the removal methods' odometry configured by `nav` (the `navigation` section)."""
    rows = []
    for dataset in dslr.datasets:
        train = load_dslr_training(dslr, pre, root, dataset)
        mean_image = mean_scan(train.static, 1)
        bench = open_set(root, dataset)
        _, test = dslr_splits(bench, dataset)
        sequences = load_sequences(bench, test, dslr.max_eval_frames)
        regions = dynamic_regions(sequences, pre.crop[dataset], dslr.max_eval_frames)
        returns = {name: real_returns(np.asarray(seq.dynamic[:dslr.max_eval_frames]), pre.crop[dataset], pre, name)
                   for name, seq in sequences}
        data = build_range_sequences(sequences, bench.projection, pre.crop[dataset], pre, train.layout.scale_m,
                                     dslr.max_eval_frames)
        predictors = {
            "copy_input": lambda name, dynamic: copy_input(dynamic),
            "mean_scan": lambda name, dynamic, m=mean_image: m.expand(len(dynamic), -1, -1, -1),
            "oracle_fill": lambda name, dynamic, d=data, r=regions: oracle_fill(dynamic, d.sequence(name)[1], r[name]),
            "oracle_delete": lambda name, dynamic, r=regions: oracle_delete(dynamic, r[name]),
            **{method: removal_predictor(method, data, returns, nav, dslr.removal, dataset) for method in METHODS},
        }
        for variant, predict in predictors.items():
            rows += chamfer_rows(data, regions, test, dataset, predict, variant, 0)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)
