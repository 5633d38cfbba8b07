"""AE_lidar's reference rows (mean_scan, pooled_code): computed without a model, in Tables 4 and A2 with n_seeds 1."""

from __future__ import annotations

import pandas as pd
import pytest
from helpers.range_data import make_set, small_params

from diffslam.experiments.ae.pipeline import write_autoencoder_tables
from diffslam.experiments.ae.references import ae_reference_records
from diffslam.experiments.catalogue import Params
from diffslam.results.records import with_references, write_records


def test_reference_rows_join_tables_4_and_A2_with_one_seed(tmp_path):
    make_set(tmp_path / "data", "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09", "10"],
                                             "slam": ["0"]})
    params = Params.model_validate(small_params(tmp_path / "data"))
    refs = ae_reference_records(params.ae, params.range_images, params.data.root)
    assert set(refs["variant"]) == {"mean_scan", "pooled_code"} and (refs["seed"] == 0).all()
    assert (refs["value"] > 0).all()
    per_run = refs[refs["table"] == "tableA2"]
    assert set(per_run["run"]) == {"08", "09", "10"}
    for variant, group in per_run.groupby("variant"):
        avg = refs[(refs["table"] == "table4") & (refs["variant"] == variant)]["value"].item()
        assert avg == pytest.approx(group[group["run"] != "08"]["value"].mean())
    write_records(refs, tmp_path / "refs.csv")
    model_rows = pd.DataFrame([("tableA2", "carla64", "09", "chamfer", "baseline", s, 1.0 + s) for s in (0, 1)] +
                              [("table4", "carla64", "avg_9_14", "chamfer", "baseline", s, 1.0 + s) for s in (0, 1)],
                              columns=refs.columns)
    tables = write_autoencoder_tables(with_references(model_rows, tmp_path / "refs.csv"), tmp_path / "tables",
                                      tmp_path / "records")
    for table in tables.values():
        refs_rows = table[table["variant"].isin(["mean_scan", "pooled_code"])]
        assert len(refs_rows) and (refs_rows["n_seeds"] == 1).all()
        assert (table.loc[table["variant"] == "baseline", "n_seeds"] == 2).all()
