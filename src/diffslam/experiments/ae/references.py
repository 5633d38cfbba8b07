"""Tables 4 and A2's reference rows: `mean_scan` and `pooled_code` under AE_lidar's Chamfer protocol.

The autoencoder is only informative if it beats a reconstruction that needs no learning: the mean
training image for every frame, and each image average-pooled to as many values as the model's code
(`diffslam.experiments.ae.model.code_values`: the vector's `range_images.model.latent`, or the feature map's
values) and upsampled back - a trivial code of the autoencoder's own size
(`diffslam.metrics.references`). Both are evaluated by `chamfer_rows` on the same frames, in the same
normalised units (the training data's scale, as a trained model's), and come out as records with seed 0
(deterministic: n_seeds 1 in the tables). No trained model is read.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from diffslam.data.benchmark import open_set
from diffslam.experiments.ae.config import AEParams
from diffslam.experiments.ae.model import code_values
from diffslam.experiments.ae.pipeline import chamfer_rows, evaluation_runs, load_training_data, scans_of
from diffslam.experiments.range_images.config import RangeImageParams
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.metrics.references import mean_scan, pooled_code
from diffslam.results.records import RECORD_COLUMNS


def ae_reference_records(ae: AEParams, ranges: RangeImageParams, root: str | Path) -> pd.DataFrame:
    """Records of Tables A2 (runs 08..14) and 4 (avg_9_14) for `mean_scan` and `pooled_code`, seed 0, on
    `ae.dataset` under `root` (`data.root`) with `ranges`' (`range_images`) preprocessing and the code size of
    `ae.model`."""
    pre = ranges.preprocess
    train = load_training_data(ae, pre, root)
    mean_image = mean_scan(scans_of(train, ae.scans), 1)
    latent = code_values(*train.static.shape[-2:], ranges.model, ae.model)
    bench = open_set(root, ae.dataset)
    runs = evaluation_runs(bench)
    data = build_range_sequences(load_sequences(bench, runs, ae.max_eval_frames), bench.projection,
                                 pre.crop[ae.dataset], pre, train.layout.scale_m, ae.max_eval_frames)
    predictors = {"mean_scan": lambda images: mean_image.expand(len(images), -1, -1, -1),
                  "pooled_code": lambda images: pooled_code(images, latent)}
    rows = []
    for variant, predict in predictors.items():
        rows += chamfer_rows(data, runs, ae.scans, ae.dataset, predict, variant, 0)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)
