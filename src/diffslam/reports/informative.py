"""Is a table's comparison informative? Whether the trained baseline beats each reference predictor.

A paired slam - baseline difference says something about the SLAM loss only when the baseline model has learned
its task. Each table carries reference rows (`diffslam.metrics.references`, one deterministic seed), those its
declaration names (`diffslam.results.tables.TableSpec.references`: e.g. Table 1 `constant_elevation` and
`ransac_plane`). The baseline *beats* a reference in a (dataset, run, metric) cell when its mean over seeds is
better (lower; higher for mIoU, precision and recall). Only the table's primary metric decides
(its declaration's `primary`: e.g. Table 1 MSE, Tables 2 / A1 / 4 / A2 Chamfer): where the baseline does
not beat a reference there, the table's verdict is "uninformative: the baseline does not beat <reference> ...".
A secondary metric where it trails a reference is reported beside the verdict, not decisive, and says whether
the gap is within the baseline's seed standard deviation (then it is seed noise, as Table 1's precision 0.0009
below RANSAC's inside a seed spread of 0.007 was).

A table declared with the "navigation" rule (Table 3: odometry on a translator's outputs, which no learning-free
predictor stands in for) is judged on the primary odometry's ATE instead (the frame-to-frame ICP), against the
`dynamic_input` reference (the odometry on the untranslated scans): a run counts where the odometry tracks the true
static scans (their ATE <= 1 m); on such a run the baseline *beats* the dynamic input when its ATE, mean over seeds,
is below the dynamic input's and on every seed the odometry travels within 20% of the true trajectory's length.
The table is informative when the baseline beats the dynamic input on most tracked runs of each dataset (more than
half; the one run of a dataset that has one). The lengths come from the KITTI-format trajectories the navigation
stage writes.

Verdict sentences stay short: up to LISTED_CASES failing cells are named in them, more are counted, and every
cell is in the comparison tables (`reference_comparisons`, `navigation_checks`) that the reports show.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.reports.load import load_kitti_poses
from diffslam.reports.paired import LOWER_IS_BETTER, METRIC_LABELS
from diffslam.results.tables import declared, find_table, primary_metrics

TRACKED_ATE_M = 1.0
LENGTH_TOLERANCE = 0.2
LISTED_CASES = 2


def better(value: float, other: float, metric: str) -> bool:
    """Whether `value` of `metric` is strictly better than `other` (lower, or higher for mIoU/precision/recall)."""
    return value < other if LOWER_IS_BETTER[metric] else value > other


def reference_comparisons(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (dataset, run, metric, reference) of a long-form table where both the baseline and the
    reference have a value: columns table, dataset, run, metric, primary (the table's primary metric: only it
    decides), reference, baseline, baseline_std (over seeds; NaN for one seed), value, beats, trail (how far the
    baseline is worse than the reference; <= 0 where it beats or ties), within_spread (it trails by less than
    its seed std: seed noise)."""
    columns = ["table", "dataset", "run", "metric", "primary", "reference", "baseline", "baseline_std", "value",
               "beats", "trail", "within_spread"]
    rows = []
    primary = primary_metrics()
    for (name, dataset, run, metric), cell in table.groupby(["table", "dataset", "run", "metric"], sort=False):
        spec = find_table(name)
        if metric not in LOWER_IS_BETTER or spec is None:
            continue
        means = dict(zip(cell["variant"], cell["mean"].astype(float), strict=True))
        spreads = dict(zip(cell["variant"], cell["std"].astype(float), strict=True)) if "std" in cell else {}
        if "baseline" not in means or not math.isfinite(means["baseline"]):
            continue
        base, std = means["baseline"], spreads.get("baseline", math.nan)
        for reference in spec.references:
            if reference in means and math.isfinite(means[reference]):
                value = means[reference]
                trail = base - value if LOWER_IS_BETTER[metric] else value - base
                rows.append((name, dataset, run, metric, primary.get(name) == metric, reference, base, std,
                             value, better(base, value, metric), trail, bool(0 < trail < std)))
    return pd.DataFrame(rows, columns=columns)


def _cells(lost: pd.DataFrame) -> str:
    """The failing cells in words when there are at most LISTED_CASES, else their count."""
    if len(lost) > LISTED_CASES:
        return f"in {len(lost)} cells, listed in the reference comparison"
    return "; ".join(f"{r.dataset} run {r.run}: baseline {r.baseline:.4g}, {r.reference} {r.value:.4g}"
                     for r in lost.itertuples())


def path_length(poses: np.ndarray) -> float:
    """Distance travelled along (N, 4, 4) poses: the sum of the steps between consecutive positions (m)."""
    return float(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1).sum())


def navigation_checks(table: pd.DataFrame, records: pd.DataFrame, trajectories_dir: str | Path) -> pd.DataFrame:
    """The navigation rule per (dataset, run, baseline seed): columns dataset, run, seed, static_ate, tracked,
    length_ratio (the odometry's distance on the translations / the true one; NaN on an untracked run), ate,
    ate_limit (dynamic_input's), ok (length within 20% and ATE below the limit).
    `table` / `records`: long forms and per-seed records; their rows of the tables declared with the
    "navigation" rule (Table 3) are judged."""
    names = [spec.name for spec in declared() if spec.rule == "navigation"]
    ate = table[table["table"].isin(names) & (table["metric"] == "ate")]
    refs = ate.set_index(["dataset", "run", "variant"])["mean"]
    base = records[records["table"].isin(names) & (records["metric"] == "ate") & (records["variant"] == "baseline")]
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
        limit = float(dynamic) if dynamic is not None else math.nan
        ok = abs(ratio - 1) <= LENGTH_TOLERANCE and float(r["value"]) < limit
        rows.append((dataset, run, seed, static, tracked, ratio, float(r["value"]), limit, bool(ok)))
    return pd.DataFrame(rows, columns=["dataset", "run", "seed", "static_ate", "tracked", "length_ratio", "ate",
                                       "ate_limit", "ok"])


def navigation_runs(checks: pd.DataFrame) -> pd.DataFrame:
    """`navigation_checks` per tracked (dataset, run): columns dataset, run, ate (the baseline's mean over seeds),
    ate_limit, length_ok (every seed within 20%), beats (both)."""
    rows = []
    for (dataset, run), group in checks[checks["tracked"]].groupby(["dataset", "run"], sort=False):
        mean, limit = float(group["ate"].mean()), float(group["ate_limit"].iloc[0])
        length_ok = bool(((group["length_ratio"] - 1).abs() <= LENGTH_TOLERANCE).all())
        rows.append((dataset, run, mean, limit, length_ok, length_ok and mean < limit))
    return pd.DataFrame(rows, columns=["dataset", "run", "ate", "ate_limit", "length_ok", "beats"])


def _most_runs_beaten(runs: pd.DataFrame) -> bool:
    """Whether the baseline beats the dynamic input on more than half of each dataset's tracked runs."""
    return all(2 * int(group["beats"].sum()) > len(group) for _, group in runs.groupby("dataset"))


def uninformative_reason(table: pd.DataFrame, records: pd.DataFrame | None = None,
                         trajectories_dir: str | Path | None = None) -> str | None:
    """Why the table's slam/baseline comparison says nothing, computed from its numbers on its primary metric;
    None when it is informative (the baseline beats every reference in every primary cell; for a navigation-rule
    table, the rule holds). A navigation-rule table without records or trajectories cannot be checked, and says so."""
    name = str(table["table"].iloc[0])
    spec = find_table(name)
    if spec is not None and spec.rule == "navigation":
        if records is None or trajectories_dir is None:
            return "uninformative: the navigation rule needs the table's records and trajectories, which were not given"
        checks = navigation_checks(table, records, trajectories_dir)
        if checks.empty or not checks["tracked"].any():
            return "uninformative: the odometry tracks the true static scans (ATE <= 1 m) on no run"
        runs = navigation_runs(checks)
        if _most_runs_beaten(runs):
            return None
        lost = runs[~runs["beats"]]
        cases = (f"on {len(lost)} of {len(runs)} tracked runs, listed in the navigation check"
                 if len(lost) > LISTED_CASES else
                 "; ".join(f"{r.dataset} run {r.run}: ATE {r.ate:.3g} m against {r.ate_limit:.3g} m"
                           + ("" if r.length_ok else ", a seed's length off by more than 20%")
                           for r in lost.itertuples()))
        return ("uninformative: the baseline does not beat dynamic_input on ATE on most tracked runs of each "
                f"dataset (the odometry on the baseline DSLR translations, mean over seeds, below dynamic_input's, "
                f"travelling within 20% of the true length): {cases}")
    comparisons = reference_comparisons(table)
    lost = comparisons[comparisons["primary"] & ~comparisons["beats"]]
    if lost.empty:
        return None
    references = list(dict.fromkeys(lost["reference"]))
    metric = spec.primary if spec is not None else ""
    label = METRIC_LABELS.get(metric, metric)
    return f"uninformative: the baseline does not beat {', '.join(references)} on {label} ({_cells(lost)})"


def secondary_note(table: pd.DataFrame) -> str:
    """The secondary metrics where the baseline trails a reference, not decisive (empty when there are none):
    each with its gap and whether that is within the baseline's seed standard deviation."""
    comparisons = reference_comparisons(table)
    lost = comparisons[~comparisons["primary"] & ~comparisons["beats"]]
    if lost.empty:
        return ""
    if len(lost) > LISTED_CASES:
        noise = int(lost["within_spread"].sum())
        return (f"Not decisive: on secondary metrics the baseline trails a reference in {len(lost)} cells, {noise} "
                "of them by less than its seed std (listed in the reference comparison).")
    parts = []
    for r in lost.itertuples():
        spread = "no seed spread" if math.isnan(r.baseline_std) else (
            f"{'within' if r.within_spread else 'beyond'} its seed std {r.baseline_std:.2g}")
        parts.append(f"{METRIC_LABELS.get(r.metric, r.metric)} on {r.dataset} run {r.run}: baseline "
                     f"{r.baseline:.4g} against {r.reference}'s {r.value:.4g} ({spread})")
    return "Not decisive (a secondary metric): " + "; ".join(parts) + "."


def reference_summary(table: pd.DataFrame, records: pd.DataFrame | None = None,
                      trajectories_dir: str | Path | None = None) -> str:
    """One sentence: in how many primary-metric cells the baseline beats each reference (then the secondary
    metrics where it trails, `secondary_note`); for a navigation-rule table (given its records and trajectories),
    on how many tracked runs and seeds the rule holds."""
    spec = find_table(str(table["table"].iloc[0]))
    if spec is not None and spec.rule == "navigation":
        if records is None or trajectories_dir is None:
            return "The navigation rule was not checked (no records or trajectories given)."
        checks = navigation_checks(table, records, trajectories_dir)
        every = checks.drop_duplicates(["dataset", "run"])
        runs = navigation_runs(checks)
        return (f"The frame-to-frame ICP tracks the true static scans (ATE <= {TRACKED_ATE_M:g} m) on "
                f"{int(every['tracked'].sum())} of {len(every)} run(s); on those, the baseline translations (mean "
                f"over seeds, every seed within 20% of the true length) beat dynamic_input's ATE on "
                f"{int(runs['beats'].sum())} of {len(runs)} run(s).")
    comparisons = reference_comparisons(table)
    primary = comparisons[comparisons["primary"]]
    if primary.empty:
        return "This table has no reference rows to compare the baseline with."
    metric = str(primary["metric"].iloc[0])
    parts = [f"{reference} in {int(group['beats'].sum())} of {len(group)} cell(s)"
             for reference, group in primary.groupby("reference", sort=False)]
    note = secondary_note(table)
    return (f"On {METRIC_LABELS.get(metric, metric)}, the baseline beats " + ", ".join(parts) + "."
            + (f" {note}" if note else ""))
