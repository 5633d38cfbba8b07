"""The toy experiment: a constant fitted to a synthetic series (a level plus Gaussian noise), the mean of a
bootstrap sample of the training split without the "SLAM" variant and its median with it, evaluated by the MSE on
the test split beside the zero guess, the table's reference predictor. Numbers only (numpy): each stage runs in
moments, its process start-up aside."""

# Imports sorted as in the clone's src/, where this module runs; here, outside any source root, ruff would take
# this package for a third-party one.
# ruff: noqa: I001
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.errors import DataError
from diffslam.experiments.common.paths import run_dir
from diffslam.experiments.toy.config import ToyParams
from diffslam.experiments.toy.tables import TABLES
from diffslam.results.records import RECORD_COLUMNS, write_results

LEVEL = 2.0
"""The series' level, which the constant should find."""


def series(params: ToyParams, split: str) -> np.ndarray:
    """The synthetic series of a split ('train' or 'test'), the same on every run."""
    rng = np.random.default_rng(0 if split == "train" else 1)
    return LEVEL + params.noise * rng.standard_normal(params.samples)


def train_toy(params: ToyParams, variant: str, seed: int, out: Path) -> float:
    """Fit the constant of one run on a bootstrap sample (by `seed`) of the training split; `out/model.json`."""
    rng = np.random.default_rng(seed)
    sample = rng.choice(series(params, "train"), params.samples)
    constant = float(np.median(sample) if variant == "slam" else np.mean(sample))
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "model.json", lambda tmp: tmp.write_text(json.dumps({"constant": constant})))
    return constant


def evaluate_toy(params: ToyParams, runs: Path, table_path: Path, records_path: Path) -> pd.DataFrame:
    """The test MSE of every run under `runs/<variant>/seed<k>/` and of the zero guess: its table and records."""
    test = series(params, "test")
    rows = [("zero_guess", 0, 0.0)]
    for variant in ("baseline", "slam"):
        for seed in params.seeds:
            path = run_dir(runs, variant, seed) / "model.json"
            if not path.is_file():
                raise DataError(f"{path}: no such model (run `diffslam train toy` first)")
            rows.append((variant, seed, json.loads(path.read_text())["constant"]))
    records = pd.DataFrame([("tableZ", "synthetic", "0", "mse", variant, seed, float(np.mean((test - c) ** 2)))
                            for variant, seed, c in rows], columns=RECORD_COLUMNS)
    return write_results(records, table_path, records_path, TABLES)
