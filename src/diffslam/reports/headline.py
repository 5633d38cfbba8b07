"""Small, numbers-only views of the results for DVC: one headline JSON per table, and trajectories as CSV.

`dvc metrics show` and `dvc exp show` print every key of every declared metrics file as a column; the full
evaluation JSONs (per sequence, per window, with protocol strings and paths) make those views unreadable.
A headline file holds, per dataset, the table's primary metric for each variant the table has (baseline,
slam and whatever references it carries: `constant_elevation`, `dynamic_input`, ...) averaged over the
table's runs, and `diff`, the mean paired slam - baseline difference (`paired.paired_differences`): so
that one changed parameter shows as a few columns. DVC cannot plot KITTI pose files, so the trajectories
are also written as x/y CSVs for `dvc plots`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.errors import DataError
from diffslam.reports.load import load_kitti_poses
from diffslam.reports.paired import paired_differences
from diffslam.results.records import load_records, load_table
from diffslam.results.tables import primary_metrics


def _number(value: float) -> float | None:
    """A JSON-safe number: rounded to 6 significant digits, None for NaN (JSON has no NaN)."""
    return None if value is None or math.isnan(value) else float(f"{value:.6g}")


def headline_metrics(table: pd.DataFrame, records: pd.DataFrame) -> dict[str, dict[str, float | None]]:
    """{dataset: {variant: mean over runs of the primary metric, ..., "diff": paired slam - baseline}}.

    The variants are those the table holds (baseline and slam first, then the references in table order);
    a `DataError` when the table is empty or not a declared table (`diffslam.results.tables`: its primary metric).
    """
    primary = primary_metrics()
    names = table["table"].unique()
    if len(names) != 1 or names[0] not in primary:
        raise DataError(f"expected rows of one table among {sorted(primary)}, got {list(names)}")
    name = names[0]
    metric = primary[name]
    rows = table[table["metric"] == metric]
    diffs = paired_differences(records[records["metric"] == metric])
    out: dict[str, dict[str, float | None]] = {}
    for dataset, group in rows.groupby("dataset", sort=False):
        variants = list(dict.fromkeys(["baseline", "slam", *group["variant"]]))
        means = group.groupby("variant")["mean"].mean()
        entry = {v: _number(float(means[v])) for v in variants if v in means.index}
        diff = diffs[(diffs["table"] == name) & (diffs["dataset"] == dataset)]["mean_diff"]
        entry["diff"] = _number(float(diff.iloc[0])) if len(diff) else None
        out[str(dataset)] = entry
    return out


def write_headline(table_path: str | Path, records_path: str | Path, out: str | Path) -> dict:
    """Write `headline_metrics` of a table file and its records file as JSON to `out`; returns it."""
    headline = headline_metrics(load_table(table_path), load_records(records_path))
    text = json.dumps(headline, indent=2, allow_nan=False) + "\n"
    atomic_write(out, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return headline


def write_trajectory_csvs(trajectories: str | Path, out_dir: str | Path) -> list[Path]:
    """Each `<dataset>/<run>/<variant>.txt` KITTI pose file under `trajectories` (Table 3's primary odometry, the
    paper's Figure 3; the second odometry's subfolders are not read) as `<out_dir>/<dataset>_<run>/<variant>.csv`
    with columns x, y (the ground-plane position, metres)."""
    files = sorted(Path(trajectories).glob("*/*/*.txt"))
    if not files:
        raise DataError(f"{trajectories}: no <dataset>/<run>/<variant>.txt trajectories")
    written = []
    for path in files:
        poses = load_kitti_poses(path)
        target = Path(out_dir) / f"{path.parent.parent.name}_{path.parent.name}" / f"{path.stem}.csv"
        frame = pd.DataFrame({"x": poses[:, 0, 3], "y": poses[:, 1, 3]}).round(4)
        atomic_write(target, lambda tmp, frame=frame: frame.to_csv(tmp, index=False))
        written.append(target)
    return written
