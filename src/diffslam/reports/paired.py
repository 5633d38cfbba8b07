"""Paired differences (SLAM loss minus baseline) with 95% t intervals, and the verdict they support.

Pairing: a `slam` record and a `baseline` record are a pair when they share table, dataset, run, metric
and seed. The trainer seeds the initial weights and the data order, so the two members of a pair differ
only in the SLAM loss. Within a (table, dataset, metric) group the pairs run over seeds and runs; the
interval is Student's t on the paired differences, mean +- t(0.975, n-1) * sd / sqrt(n). It needs at
least two pairs; with one the difference is shown without an interval.
"""

from __future__ import annotations

import math

import pandas as pd
from scipy import stats

from diffslam.reports.paper import paper_value

# Whether a smaller value of a metric is better. Metrics absent here (e.g. frame counts) get no verdict.
LOWER_IS_BETTER = {"mse": True, "chamfer": True, "ate": True, "rpe_trans": True, "rpe_rot": True,
                   "miou": False, "precision": False, "recall": False}
METRIC_LABELS = {"mse": "MSE", "chamfer": "Chamfer distance", "ate": "ATE", "rpe_trans": "RPE (translation)",
                 "rpe_rot": "RPE (rotation)", "miou": "mIoU", "precision": "precision", "recall": "recall",
                 "frames": "frames"}
OUTCOME_WORDS = {"holds": "holds", "contradicted": "is contradicted", "not established": "is not established",
                 "untestable": "cannot be tested"}
PAIR_KEY = ["table", "dataset", "run", "metric", "seed"]
GROUP_KEY = ["table", "dataset", "metric"]


def paired_differences(records: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Per (table, dataset, metric): mean of slam - baseline over the paired (run, seed) records, with its CI.

    Columns: table, dataset, metric, n_pairs, runs (the runs paired over, comma-separated), mean_diff, ci_low,
    ci_high (NaN below two pairs), paper_diff (the paper's slam - baseline, averaged over the same runs; NaN
    where the paper has none), lower_is_better (None for metrics without a direction), outcome.
    """
    slam = records[records["variant"] == "slam"].set_index(PAIR_KEY)["value"]
    base = records[records["variant"] == "baseline"].set_index(PAIR_KEY)["value"]
    diffs = (slam - base).dropna().rename("diff").reset_index()
    rows = []
    for (table, dataset, metric), group in diffs.groupby(GROUP_KEY, sort=False):
        d = group["diff"].to_numpy(dtype=float)
        n = len(d)
        mean = float(d.mean())
        low = high = math.nan
        if n >= 2:
            sem = float(d.std(ddof=1)) / math.sqrt(n)
            half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sem
            low, high = mean - half, mean + half
        runs = sorted(group["run"].astype(str).unique())
        lower = LOWER_IS_BETTER.get(metric)
        rows.append({"table": table, "dataset": dataset, "metric": metric, "n_pairs": n, "runs": ",".join(runs),
                     "mean_diff": mean, "ci_low": low, "ci_high": high,
                     "paper_diff": _paper_diff(table, dataset, metric, runs), "lower_is_better": lower,
                     "outcome": claim_outcome(low, high, lower)})
    columns = ["table", "dataset", "metric", "n_pairs", "runs", "mean_diff", "ci_low", "ci_high", "paper_diff",
               "lower_is_better", "outcome"]
    return pd.DataFrame(rows, columns=columns)


def _paper_diff(table: str, dataset: str, metric: str, runs: list[str]) -> float:
    diffs = []
    for run in runs:
        s, b = (paper_value(table, dataset, run, metric, v) for v in ("slam", "baseline"))
        if s is not None and b is not None:
            diffs.append(s - b)
    return sum(diffs) / len(diffs) if diffs else math.nan


def claim_outcome(ci_low: float, ci_high: float, lower_is_better: bool | None) -> str:
    """Whether "the SLAM loss improves the metric" holds given the CI of slam - baseline.

    "holds": the whole interval lies on the improving side of zero; "contradicted": on the worsening side;
    "not established": the interval contains zero; "untestable": no interval (fewer than two pairs) or a
    metric without a better direction.
    """
    if lower_is_better is None or math.isnan(ci_low) or math.isnan(ci_high):
        return "untestable"
    improving_low, improving_high = (ci_low, ci_high) if lower_is_better else (-ci_high, -ci_low)
    if improving_high < 0:
        return "holds"
    if improving_low > 0:
        return "contradicted"
    return "not established"


def _clause(row: pd.Series) -> str:
    label = METRIC_LABELS.get(row["metric"], row["metric"])
    where = f"{label} on {row['dataset']}"
    n = int(row["n_pairs"])
    if row["outcome"] == "untestable":
        return f"for {where} it cannot be tested (slam - baseline = {row['mean_diff']:.4g} from {n} pair)"
    ci = f"slam - baseline = {row['mean_diff']:.4g}, 95% CI [{row['ci_low']:.4g}, {row['ci_high']:.4g}], {n} pairs"
    verb = {"holds": "it holds", "contradicted": "it is contradicted (the SLAM loss makes it worse)",
            "not established": "it is not established (the interval contains zero)"}[row["outcome"]]
    return f"for {where} {verb} ({ci})"


def verdict(differences: pd.DataFrame, table: str) -> str:
    """One sentence, computed from `paired_differences` rows of `table`: does "the SLAM loss improves X" hold?"""
    rows = differences[(differences["table"] == table) & differences["lower_is_better"].notna()]
    if rows.empty:
        return f"{table}: no paired slam/baseline results, so the paper's claim cannot be tested here."
    clauses = "; ".join(_clause(r) for _, r in rows.iterrows())
    counts = rows["outcome"].value_counts()
    tally = ", ".join(f"{label} for {int(counts[outcome])}" for outcome, label in OUTCOME_WORDS.items()
                      if outcome in counts)
    return (f"The paper's claim that the SLAM loss improves the results of {table} {tally} of the "
            f"{len(rows)} metric(s) here: {clauses}.")
