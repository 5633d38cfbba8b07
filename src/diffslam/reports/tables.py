"""Long-form result tables: one row per (table, dataset, run, metric, variant), over seeds.

Columns: table, dataset, run, metric, variant, mean, std, n_seeds, paper. `std` is the sample standard
deviation over seeds (ddof=1; NaN for one seed); `paper` is the paper's value for the cell or empty.
Beside each table, its per-seed records (columns KEY + seed + value) go to `metrics/records/<table>.csv`
so that reports can compute paired differences over seeds and runs.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.reports.paper import paper_value

KEY = ["table", "dataset", "run", "metric", "variant"]
COLUMNS = [*KEY, "mean", "std", "n_seeds", "paper"]
RECORD_COLUMNS = [*KEY, "seed", "value"]


def aggregate_seeds(records: pd.DataFrame) -> pd.DataFrame:
    """Per-seed records (columns KEY + seed + value) -> the long-form table with the paper's values."""
    missing = {*KEY, "seed", "value"} - set(records.columns)
    if missing:
        raise ValueError(f"records lack columns {sorted(missing)}")
    records = records.astype({"run": str})
    grouped = records.groupby(KEY, sort=False)["value"]
    table = grouped.agg(mean="mean", std="std", n_seeds="count").reset_index()
    table["paper"] = [paper_value(*(str(r[k]) for k in KEY)) for _, r in table.iterrows()]
    return table[COLUMNS]


def write_table(table: pd.DataFrame, path: str | Path) -> Path:
    """Write a long-form table as CSV atomically (a temporary file renamed into place)."""
    return atomic_write(path, lambda tmp: table[COLUMNS].to_csv(tmp, index=False, float_format="%.6g"))


def write_records(records: pd.DataFrame, path: str | Path) -> Path:
    """Write per-seed records (columns KEY + seed + value) as CSV atomically."""
    return atomic_write(path, lambda tmp: records[RECORD_COLUMNS].to_csv(tmp, index=False, float_format="%.8g"))


def write_results(records: pd.DataFrame, table_path: str | Path, records_path: str | Path) -> pd.DataFrame:
    """Aggregate per-seed `records` and write both the long-form table and the records (atomically)."""
    table = aggregate_seeds(records)
    write_records(records, records_path)
    write_table(table, table_path)
    return table
