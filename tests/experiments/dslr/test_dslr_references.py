"""DSLR's reference rows (copy_input, mean_scan, the oracles, the removal methods): computed without a model, in
Tables 2 and A1 with n_seeds 1, each Chamfer distance split into its dynamic and static parts."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.range_data import make_set, small_params

from diffslam.data.benchmark import open_set
from diffslam.experiments.catalogue import Params
from diffslam.experiments.dslr.evaluation import write_dslr_chamfer_tables
from diffslam.experiments.dslr.pipeline import load_dslr_training
from diffslam.experiments.dslr.references import REFERENCES, dslr_reference_records
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.experiments.range_images.losses import chamfer_per_scan


def test_reference_rows_join_tables_2_and_A1_with_one_seed(tmp_path):
    make_set(tmp_path / "data", "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09", "10"],
                                             "slam": ["0"]}, frames=8)
    params = Params.model_validate(small_params(tmp_path / "data"))
    refs = dslr_reference_records(params.dslr, params.range_images.preprocess, params.navigation,
                                  params.data.root)
    assert set(refs["variant"]) == set(REFERENCES) and (refs["seed"] == 0).all()
    # copy_input is the dynamic scan scored against its static pair, in the training data's units
    pre = params.range_images.preprocess
    bench = open_set(params.data.root, "carla64")
    scale = load_dslr_training(params.dslr, pre, params.data.root, "carla64").layout.scale_m
    data = build_range_sequences(load_sequences(bench, ["09"], params.dslr.max_eval_frames), bench.projection,
                                 pre.crop["carla64"], pre, scale, params.dslr.max_eval_frames)
    dynamic, static, _ = data.sequence("09")
    run = refs[(refs["table"] == "tableA1") & (refs["run"] == "09")]
    copy = run[(run["variant"] == "copy_input") & (run["metric"] == "chamfer")]
    assert copy["value"].item() == pytest.approx(float(np.mean(chamfer_per_scan(dynamic, static, data.layout))))
    assert np.isfinite(refs["value"]).all() and (refs["value"] >= 0).all()
    value = run.set_index(["variant", "metric"])["value"]
    for variant in REFERENCES:  # the two parts add up to the paper's Chamfer distance
        assert value[variant, "chamfer_dynamic"] + value[variant, "chamfer_static"] == pytest.approx(
            value[variant, "chamfer"])
    assert value["oracle_fill", "chamfer"] < value["copy_input", "chamfer"]
    assert value["oracle_fill", "chamfer_dynamic"] < value["copy_input", "chamfer_dynamic"]
    tables = write_dslr_chamfer_tables(refs, tmp_path / "tables", tmp_path / "records")
    for table in tables.values():
        assert set(table["variant"]) == set(REFERENCES) and (table["n_seeds"] == 1).all()
    t2 = tables["table2"]
    a1 = tables["tableA1"]
    for variant in ("copy_input", "mean_scan"):
        for metric in ("chamfer", "chamfer_dynamic", "chamfer_static"):
            rows = (t2["variant"] == variant) & (t2["metric"] == metric)
            assert t2.loc[rows, "mean"].item() == pytest.approx(
                a1.loc[(a1["variant"] == variant) & (a1["metric"] == metric), "mean"].mean())
