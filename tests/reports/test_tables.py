"""Long-form tables: aggregation over seeds and the paper's values joined by key."""

import math

import pandas as pd

from diffslam.results.records import COLUMNS, write_results


def test_aggregate_and_paper_column(tmp_path):
    rows = [("table1", "semantickitti", "test", "mse", "slam", s, v) for s, v in [(0, 1.0), (1, 3.0)]]
    rows += [("table1", "semantickitti", "test", "mse", "baseline", 0, 2.0), ("table9", "x", "1", "m", "slam", 0, 5.0)]
    records = pd.DataFrame(rows, columns=["table", "dataset", "run", "metric", "variant", "seed", "value"])
    table = write_results(records, tmp_path / "t.csv", tmp_path / "r.csv")
    back = pd.read_csv(tmp_path / "t.csv")
    assert list(back.columns) == COLUMNS and len(pd.read_csv(tmp_path / "r.csv")) == 4
    slam = table[(table.variant == "slam") & (table.table == "table1")].iloc[0]
    assert slam["mean"] == 2.0 and math.isclose(slam["std"], math.sqrt(2.0)) and slam["n_seeds"] == 2
    assert slam["paper"] == 0.72
    assert math.isnan(table[table.table == "table9"].iloc[0]["paper"])
