"""Long-form result tables and their per-seed records: the columns, writing and reading them.

A table has one row per (table, dataset, run, metric, variant), over seeds. Columns: table, dataset, run,
metric, variant, mean, std, n_seeds, paper. `std` is the sample standard deviation over seeds (ddof=1; NaN for
one seed); `paper` is the paper's value for the cell or empty. Beside each table, its per-seed records (columns
KEY + seed + value) go to `metrics/records/<table>.csv` so that reports can compute paired differences over
seeds and runs. The paper's values come from the tables' declarations (`diffslam.results.tables`). Each reader
checks the columns it relies on and raises `DataError` naming the file, so a stage or report fails with a clear
message when a stage wrote something unexpected.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.errors import DataError
from diffslam.inputs import mark_input
from diffslam.results.tables import TableSpec, paper_value

KEY = ["table", "dataset", "run", "metric", "variant"]
COLUMNS = [*KEY, "mean", "std", "n_seeds", "paper"]
RECORD_COLUMNS = [*KEY, "seed", "value"]
RECORDS_DIR = Path("metrics/records")


def aggregate_seeds(records: pd.DataFrame, tables: Sequence[TableSpec] | None = None) -> pd.DataFrame:
    """Per-seed records (columns KEY + seed + value) -> the long-form table with the paper's values, those of
    `tables` (an experiment's own declarations; None: the declared tables, `tables.paper_value`)."""
    missing = {*KEY, "seed", "value"} - set(records.columns)
    if missing:
        raise ValueError(f"records lack columns {sorted(missing)}")
    records = records.astype({"run": str})
    grouped = records.groupby(KEY, sort=False)["value"]
    table = grouped.agg(mean="mean", std="std", n_seeds="count").reset_index()
    lookup = paper_value if tables is None else _paper_of(tables)
    table["paper"] = [lookup(*(str(r[k]) for k in KEY)) for _, r in table.iterrows()]
    return table[COLUMNS]


def _paper_of(tables: Sequence[TableSpec]):
    """`paper_value` over `tables` only: (table, dataset, run, metric, variant) -> the paper's value or None."""
    specs = {spec.name: spec for spec in tables}
    return lambda name, *cell: specs[name].paper.get(cell) if name in specs else None


def write_table(table: pd.DataFrame, path: str | Path) -> Path:
    """Write a long-form table as CSV atomically (a temporary file renamed into place)."""
    return atomic_write(path, lambda tmp: table[COLUMNS].to_csv(tmp, index=False, float_format="%.6g"))


def write_records(records: pd.DataFrame, path: str | Path) -> Path:
    """Write per-seed records (columns KEY + seed + value) as CSV atomically."""
    return atomic_write(path, lambda tmp: records[RECORD_COLUMNS].to_csv(tmp, index=False, float_format="%.8g"))


def write_results(records: pd.DataFrame, table_path: str | Path, records_path: str | Path,
                  tables: Sequence[TableSpec] | None = None) -> pd.DataFrame:
    """Aggregate per-seed `records` (the paper's values from `tables`, as `aggregate_seeds`) and write both the
    long-form table and the records (atomically)."""
    table = aggregate_seeds(records, tables)
    write_records(records, records_path)
    write_table(table, table_path)
    return table


def read_csv(path: str | Path, required: list[str]) -> pd.DataFrame:
    """A result CSV with at least the columns `required` and one row (key columns read as strings)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file (has its pipeline stage run?)")
    mark_input(path)
    try:
        frame = pd.read_csv(path, dtype={"run": str, "dataset": str, "table": str, "metric": str, "variant": str})
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: not a readable CSV file: {err}") from None
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise DataError(f"{path}: missing columns {missing}")
    if frame.empty:
        raise DataError(f"{path}: holds no rows")
    return frame


def load_table(path: str | Path) -> pd.DataFrame:
    """A long-form table (`table, dataset, run, metric, variant, mean, std, n_seeds, paper`)."""
    return read_csv(path, COLUMNS)[COLUMNS]


def records_path(table_path: str | Path, records_dir: str | Path = RECORDS_DIR) -> Path:
    """The per-seed records file that stands beside a table: `metrics/records/<table file stem>.csv`."""
    return Path(records_dir) / f"{Path(table_path).stem}.csv"


def load_records(path: str | Path) -> pd.DataFrame:
    """Per-seed records (`table, dataset, run, metric, variant, seed, value`); value must be finite."""
    frame = read_csv(path, RECORD_COLUMNS)[RECORD_COLUMNS]
    values = pd.to_numeric(frame["value"], errors="coerce")
    if not np.isfinite(values).all():
        raise DataError(f"{path}: column 'value' holds NaN, inf or non-numbers")
    return frame.assign(value=values)


def with_references(records: pd.DataFrame, references_path: str | Path | None) -> pd.DataFrame:
    """`records` with the reference predictors' records of `references_path` (a records CSV, e.g.
    metrics/references/ae.csv) appended; unchanged for None."""
    if references_path is None:
        return records
    return pd.concat([records, load_records(references_path)], ignore_index=True)
