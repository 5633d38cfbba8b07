"""Is a table's comparison informative? Whether the trained baseline beats each reference predictor (issue 11).

A paired slam - baseline difference says something about the SLAM loss only when the baseline model has learned
its task. Each table carries reference rows (`diffslam.metrics.references`, one deterministic seed): Table 1
`constant_elevation` and `ransac_plane`, Tables 2 / A1 `copy_input` and `mean_scan`, Tables 4 / A2 `mean_scan`
and `pooled_code`. The baseline *beats* a reference when its mean over seeds is better (lower; higher for mIoU,
precision and recall) in every (dataset, run, metric) cell where both stand. Where it does not, the table's
verdict is "uninformative: the baseline does not beat <reference>".

Table 3 has no learned-free predictor of DSLR's output; its rule (issue 11, section 3): on every run where
KISS-ICP tracks the true static scans (their ATE <= 1 m), KISS-ICP on each baseline DSLR translation travels
within 20% of the true trajectory's length and has ATE <= 3 x the `dynamic_input` reference's. The lengths
come from the KITTI-format trajectories the navigation stage writes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.reports.load import load_kitti_poses
from diffslam.reports.paired import LOWER_IS_BETTER

REFERENCES = {"table1": ("constant_elevation", "ransac_plane"),
              "table2": ("copy_input", "mean_scan"), "tableA1": ("copy_input", "mean_scan"),
              "table4": ("mean_scan", "pooled_code"), "tableA2": ("mean_scan", "pooled_code")}
TRACKED_ATE_M = 1.0
LENGTH_TOLERANCE = 0.2
ATE_FACTOR = 3.0


def better(value: float, other: float, metric: str) -> bool:
    """Whether `value` of `metric` is strictly better than `other` (lower, or higher for mIoU/precision/recall)."""
    return value < other if LOWER_IS_BETTER[metric] else value > other


def reference_comparisons(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (dataset, run, metric, reference) of a long-form table where both the baseline and the
    reference have a value: columns table, dataset, run, metric, reference, baseline, value, beats."""
    columns = ["table", "dataset", "run", "metric", "reference", "baseline", "value", "beats"]
    rows = []
    for (name, dataset, run, metric), cell in table.groupby(["table", "dataset", "run", "metric"], sort=False):
        if metric not in LOWER_IS_BETTER:
            continue
        means = dict(zip(cell["variant"], cell["mean"].astype(float), strict=True))
        if "baseline" not in means or not math.isfinite(means["baseline"]):
            continue
        for reference in REFERENCES.get(name, ()):
            if reference in means and math.isfinite(means[reference]):
                rows.append((name, dataset, run, metric, reference, means["baseline"], means[reference],
                             better(means["baseline"], means[reference], metric)))
    return pd.DataFrame(rows, columns=columns)


def path_length(poses: np.ndarray) -> float:
    """Distance travelled along (N, 4, 4) poses: the sum of the steps between consecutive positions (m)."""
    return float(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1).sum())


def navigation_checks(table: pd.DataFrame, records: pd.DataFrame, trajectories_dir: str | Path) -> pd.DataFrame:
    """Table 3's rule per (dataset, run, baseline seed): columns dataset, run, seed, static_ate, tracked,
    length_ratio (KISS-ICP's distance on the translations / the true one; NaN on an untracked run), ate,
    ate_limit (3 x dynamic_input's), ok (length within 20% and ATE within the limit).
    `table` / `records`: Table 3's long form and its per-seed records."""
    ate = table[(table["table"] == "table3") & (table["metric"] == "ate")]
    refs = ate.set_index(["dataset", "run", "variant"])["mean"]
    base = records[(records["table"] == "table3") & (records["metric"] == "ate") & (records["variant"] == "baseline")]
    rows = []
    for _, r in base.iterrows():
        dataset, run, seed = str(r["dataset"]), str(r["run"]), int(r["seed"])
        static, dynamic = refs.get((dataset, run, "true_static")), refs.get((dataset, run, "dynamic_input"))
        tracked = static is not None and static <= TRACKED_ATE_M
        ratio = math.nan
        if tracked:  # an untracked run is not judged, and its trajectories are not read
            folder = Path(trajectories_dir) / dataset / run
            truth = path_length(load_kitti_poses(folder / "ground_truth.txt"))
            travelled = path_length(load_kitti_poses(folder / f"baseline_seed{seed}.txt"))
            ratio = travelled / truth if truth > 0 else math.nan
        limit = ATE_FACTOR * dynamic if dynamic is not None else math.nan
        ok = abs(ratio - 1) <= LENGTH_TOLERANCE and float(r["value"]) <= limit
        rows.append((dataset, run, seed, static, tracked, ratio, float(r["value"]), limit, bool(ok)))
    return pd.DataFrame(rows, columns=["dataset", "run", "seed", "static_ate", "tracked", "length_ratio", "ate",
                                       "ate_limit", "ok"])


def uninformative_reason(table: pd.DataFrame, records: pd.DataFrame | None = None,
                         trajectories_dir: str | Path | None = None) -> str | None:
    """Why the table's slam/baseline comparison says nothing, computed from its numbers; None when it is
    informative (the baseline beats every reference in every cell; for Table 3, the navigation rule holds).
    Table 3 without records or trajectories cannot be checked, and says so."""
    name = str(table["table"].iloc[0])
    if name == "table3":
        if records is None or trajectories_dir is None:
            return "uninformative: the navigation rule needs Table 3's records and trajectories, which were not given"
        checks = navigation_checks(table, records, trajectories_dir)
        failed = checks[checks["tracked"] & ~checks["ok"]]
        if checks.empty or not checks["tracked"].any():
            return "uninformative: KISS-ICP tracks the true static scans (ATE <= 1 m) on no run"
        if failed.empty:
            return None
        cases = "; ".join(f"{r.dataset} run {r.run} seed {r.seed}: length {r.length_ratio:.2f} x the true one, "
                          f"ATE {r.ate:.3g} m against {r.ate_limit:.3g} m (3 x dynamic_input)"
                          for r in failed.itertuples())
        return ("uninformative: the baseline does not beat dynamic_input (KISS-ICP on the baseline DSLR "
                f"translations must travel within 20% of the true length with ATE <= 3 x dynamic_input's): {cases}")
    comparisons = reference_comparisons(table)
    lost = comparisons[~comparisons["beats"]]
    if lost.empty:
        return None
    references = list(dict.fromkeys(lost["reference"]))
    cases = "; ".join(f"{r.metric} on {r.dataset} run {r.run}: baseline {r.baseline:.4g}, {r.reference} {r.value:.4g}"
                      for r in lost.itertuples())
    return f"uninformative: the baseline does not beat {', '.join(references)} ({cases})"


def reference_summary(table: pd.DataFrame, records: pd.DataFrame | None = None,
                      trajectories_dir: str | Path | None = None) -> str:
    """One sentence: in how many cells the baseline beats each reference; for Table 3 (given its records and
    trajectories), on how many tracked runs and seeds the navigation rule holds."""
    if str(table["table"].iloc[0]) == "table3":
        if records is None or trajectories_dir is None:
            return "The navigation rule was not checked (no records or trajectories given)."
        checks = navigation_checks(table, records, trajectories_dir)
        runs = checks.drop_duplicates(["dataset", "run"])
        tracked = checks[checks["tracked"]]
        return (f"KISS-ICP tracks the true static scans (ATE <= {TRACKED_ATE_M:g} m) on {int(runs['tracked'].sum())} "
                f"of {len(runs)} run(s); on those, the baseline translations travel within 20% of the true length "
                f"with ATE <= 3 x dynamic_input's for {int(tracked['ok'].sum())} of {len(tracked)} (run, seed) "
                "pair(s).")
    comparisons = reference_comparisons(table)
    if comparisons.empty:
        return "This table has no reference rows to compare the baseline with."
    parts = [f"{reference} in {int(group['beats'].sum())} of {len(group)} cell(s)"
             for reference, group in comparisons.groupby("reference", sort=False)]
    return "The baseline beats " + ", ".join(parts) + "."
