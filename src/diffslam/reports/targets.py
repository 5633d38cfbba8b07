"""The overview's checklist: every declared target with its measured values and whether it is met, computed from
the table files.

The targets are the experiments' own (`diffslam.results.targets.TargetSpec`: each experiment declares them beside
its tables, and `diffslam.experiments.declared` registers them in the checklist's order): each names its group, its
wording, and how it is measured, one of the generic measures here (`MEASURES`) with its parameters (the table,
metric and reference variant, the factor...). This module names no model, so that a new experiment's targets
reach the checklist through their declarations alone. Each target is one line: what it asks, the values measured
(per seed, run or dataset, as the target is stated), and whether it is met. The inputs are the long-form tables and
their per-seed records as the pipeline writes them (`tables/*.csv`, `metrics/records/*.csv`), the navigation
stage's trajectories, the benchmark's statistics and the SLAM-branch check; a target whose inputs are missing is
listed as not measured rather than left out, so that the checklist always shows every target.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from diffslam.reports.informative import LENGTH_TOLERANCE, TRACKED_ATE_M, navigation_checks
from diffslam.reports.paired import METRIC_LABELS
from diffslam.results.records import load_records, load_table, records_path
from diffslam.results.targets import TargetSpec, declared_targets

NAVIGATION_RULE = {"tracked_ate_m": TRACKED_ATE_M, "length_tolerance": LENGTH_TOLERANCE}
"""The navigation rule's thresholds (`informative`), the format fields a target's wording may name."""


@dataclass(frozen=True)
class Target:
    """One checklist line: `met` is None when the rows it needs are missing (not measured)."""

    section: str
    target: str
    measured: str
    met: bool | None
    required: bool = True


@dataclass(frozen=True)
class Inputs:
    """What the measures read: all tables' long forms and all their per-seed records (each concatenated), the
    navigation stage's trajectories folder, the benchmark's statistics (`metrics/dataset.json`) and the SLAM-branch
    check (`metrics/slam_branch.json`), each None where not given."""

    tables: pd.DataFrame
    records: pd.DataFrame
    trajectories_dir: str | Path | None = None
    dataset_stats: dict | None = None
    slam_branch: dict | None = None


Result = tuple[str, bool | None]
"""A measure's (measured text, met): met None when not measured."""


def _reference(table: pd.DataFrame, name: str, variant: str, metric: str) -> dict[tuple[str, str], float]:
    rows = table[(table["table"] == name) & (table["variant"] == variant) & (table["metric"] == metric)]
    return {(str(r.dataset), str(r.run)): float(r.mean) for r in rows.itertuples()}


def _baseline(records: pd.DataFrame, name: str, metric: str) -> pd.DataFrame:
    return records[(records["table"] == name) & (records["variant"] == "baseline") & (records["metric"] == metric)]


def _ratio(inputs: Inputs, table: str, metric: str, reference: str, factor: float | None, where: str,
           reference_metric: str | None = None) -> Result:
    """Every baseline seed of every (dataset, run) of `table`: its `metric` <= factor x the reference's (or, with
    `factor` None, strictly below it); the reference's `reference_metric` (None: `metric` too); `where` "dataset"
    labels the values by dataset, "run" by dataset and run."""
    refs = _reference(inputs.tables, table, reference, reference_metric or metric)
    parts, met = [], []
    for (dataset, run), group in _baseline(inputs.records, table, metric).groupby(["dataset", "run"], sort=False):
        ref = refs.get((str(dataset), str(run)))
        if ref is None or not math.isfinite(ref) or ref == 0:
            continue
        ratios = [float(v) / ref for v in group.sort_values("seed")["value"]]
        ok = all(r <= factor for r in ratios) if factor is not None else all(r < 1 for r in ratios)
        met.append(ok)
        label = dataset if where == "dataset" else f"{dataset} {run}"
        parts.append(f"{label}: " + ", ".join(f"{r:.2f}" for r in ratios))
    if not met:
        return f"not measured (no baseline and {reference} rows in {table})", None
    return f"baseline / {reference} per seed: " + "; ".join(parts), all(met)


def _at_least(inputs: Inputs, table: str, metric: str, reference: str) -> Result:
    """Every baseline seed's `metric` of `table` is at least the reference's (higher is better), per dataset."""
    refs = _reference(inputs.tables, table, reference, metric)
    parts, met = [], []
    for (dataset, run), group in _baseline(inputs.records, table, metric).groupby(["dataset", "run"], sort=False):
        ref = refs.get((str(dataset), str(run)))
        if ref is None:
            continue
        values = group.sort_values("seed")["value"].astype(float).tolist()
        met.append(all(v >= ref for v in values))
        parts.append(f"{dataset}: baseline " + ", ".join(f"{v:.3f}" for v in values) + f" against {ref:.3f}")
    if not met:
        return f"not measured (no baseline and {reference} rows in {table})", None
    return "; ".join(parts), all(met)


def _navigation(inputs: Inputs, table: str) -> Result:
    """The navigation rule (`informative.navigation_checks`) per tracked run and baseline seed; not measured
    without `table`'s records or the trajectories."""
    if inputs.trajectories_dir is None or inputs.records[inputs.records["table"] == table].empty:
        return f"not measured (no {table} records or no trajectories folder)", None
    checks = navigation_checks(inputs.tables, inputs.records, inputs.trajectories_dir)
    tracked = checks[checks["tracked"]]
    if tracked.empty:
        return "not measured (the odometry tracks the true static scans on no run)", None
    parts = [f"{d} run {r}: " + ", ".join(f"length {c.length_ratio:.2f} x, ATE {c.ate:.3g} / {c.ate_limit:.3g} m"
                                          for c in group.sort_values("seed").itertuples())
             for (d, r), group in tracked.groupby(["dataset", "run"], sort=False)]
    return "per seed: " + "; ".join(parts), bool(tracked["ok"].all())


def _beats_on_runs(inputs: Inputs, table: str, metric: str, reference: str, runs_needed: Mapping[str, int],
                   unit: str, statistic: str = "every_seed") -> Result:
    """Per run of `table`: whether every baseline seed's `metric` (`statistic` "every_seed"), or their mean
    ("mean"), is below the reference's; met when that holds on at least `runs_needed[dataset]` runs of each dataset
    (values in `unit`)."""
    refs = _reference(inputs.tables, table, reference, metric)
    beaten: dict[str, int] = {}
    parts = []
    for (dataset, run), group in _baseline(inputs.records, table, metric).groupby(["dataset", "run"], sort=False):
        ref = refs.get((str(dataset), str(run)))
        if ref is None:
            continue
        values = group.sort_values("seed")["value"].astype(float).tolist()
        if statistic == "mean":
            values = [sum(values) / len(values)]
        beaten[str(dataset)] = beaten.get(str(dataset), 0) + all(v < ref for v in values)
        parts.append(f"{dataset} run {run}: " + ", ".join(f"{v:.3g}" for v in values) + f" / {ref:.3g} {unit}")
    if not parts:
        return f"not measured (no baseline and {reference} rows in {table})", None
    met = all(beaten.get(d, 0) >= need for d, need in runs_needed.items())
    label = METRIC_LABELS.get(metric, metric)
    what = "mean over seeds" if statistic == "mean" else "per seed"
    return f"baseline {label} {what} / {reference}'s: " + "; ".join(parts), met


def _travel(inputs: Inputs, table: str, tolerance: float) -> Result:
    """The primary odometry's length on the baseline outputs over the true length
    (`informative.navigation_checks`), per run and seed: within `tolerance` of 1 on every run (a run the odometry
    cannot track reads NaN: not met)."""
    if inputs.trajectories_dir is None or inputs.records[inputs.records["table"] == table].empty:
        return f"not measured (no {table} records or no trajectories folder)", None
    checks = navigation_checks(inputs.tables, inputs.records, inputs.trajectories_dir)
    if checks.empty or checks["length_ratio"].isna().all():
        return "not measured (no baseline trajectories)", None
    parts = [f"{d} run {r}: " + ", ".join(f"{c.length_ratio:.2f}" for c in group.sort_values("seed").itertuples())
             for (d, r), group in checks.groupby(["dataset", "run"], sort=False)]
    ok = ((checks["length_ratio"] - 1).abs() <= tolerance).all()
    return "length / true length per seed: " + "; ".join(parts), bool(ok)


def _slam_branch(inputs: Inputs, length: float, heading_deg: float) -> Result:
    """The SLAM-branch check's medians on every model's outputs: step-length error <= `length` (a fraction) and
    heading error <= `heading_deg`; each beside the medians on the model's targets."""
    models = (inputs.slam_branch or {}).get("models", {})
    if not models:
        return "not measured (no SLAM-branch check)", None
    parts, met = [], []
    for model, entry in models.items():
        m = entry["median"]["output"]
        got, heading = m.get("length"), m.get("heading_deg")
        met.append(got is not None and heading is not None and got <= length and heading <= heading_deg)
        target = entry["median"]["target"]
        parts.append(f"{model}: outputs {_pct(got)}, {_deg(heading)} (targets {_pct(target.get('length'))}, "
                     f"{_deg(target.get('heading_deg'))})")
    return "; ".join(parts), all(met)


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} %"


def _deg(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3f} deg"


def _reference_floor(inputs: Inputs, table: str, metric: str, reference: str, minimum: float, unit: str) -> Result:
    """The reference's `metric` of `table` at least `minimum` on every dataset (values in `unit`)."""
    refs = _reference(inputs.tables, table, reference, metric)
    if not refs:
        return f"not measured (no {reference} row in {table})", None
    return "; ".join(f"{d}: {v:.4g} {unit}" for (d, _), v in refs.items()), all(v >= minimum for v in refs.values())


def _tracked(inputs: Inputs, table: str, metric: str, reference: str, unit: str) -> Result:
    """The reference's `metric` of `table` within the navigation rule's tracking limit (`informative.TRACKED_ATE_M`)
    on every run (values in `unit`)."""
    refs = _reference(inputs.tables, table, reference, metric)
    if not refs:
        return f"not measured (no {reference} rows in {table})", None
    text = "; ".join(f"{d} run {r}: {v:.3g} {unit}" for (d, r), v in refs.items())
    return text, all(v <= TRACKED_ATE_M for v in refs.values())


def _reference_gap(inputs: Inputs, table: str, metric: str, worse: str, better: str, factor: float, margin: float,
                   runs_needed: Mapping[str, int], unit: str) -> Result:
    """Per run of `table`: whether the `worse` reference's `metric` is at least `factor` x and `margin` more than the
    `better` one's; met when that holds on at least `runs_needed[dataset]` runs of each dataset (values in `unit`)."""
    high = _reference(inputs.tables, table, worse, metric)
    low = _reference(inputs.tables, table, better, metric)
    runs = [key for key in high if key in low]
    if not runs:
        return f"not measured (no {worse} and {better} rows in {table})", None
    gap = {key: high[key] >= factor * low[key] and high[key] >= low[key] + margin for key in runs}
    text = "; ".join(f"{d} run {r}: {high[d, r]:.3g} / {low[d, r]:.3g} {unit}" for d, r in runs)
    met = all(sum(gap[k] for k in runs if k[0] == d) >= need for d, need in runs_needed.items())
    return text, met


def _gap_recovered(inputs: Inputs, table: str, metric: str, variant: str, worse: str, better: str, share: float,
                   runs_needed: Mapping[str, int], unit: str) -> Result:
    """Per run of `table`: whether `variant`'s `metric` (its mean over seeds) removes at least `share` of the gap
    between the `worse` and the `better` reference (<= better + (1 - share) x (worse - better)); met when that holds
    on at least `runs_needed[dataset]` runs of each dataset (values in `unit`, the share removed in brackets)."""
    got = _reference(inputs.tables, table, variant, metric)
    high = _reference(inputs.tables, table, worse, metric)
    low = _reference(inputs.tables, table, better, metric)
    runs = [key for key in got if key in high and key in low]
    if not runs:
        return f"not measured (no {variant}, {worse} and {better} rows in {table})", None
    ok = {key: got[key] <= low[key] + (1 - share) * (high[key] - low[key]) for key in runs}
    parts = []
    for d, r in runs:
        gap = high[d, r] - low[d, r]
        removed = (high[d, r] - got[d, r]) / gap if gap > 0 else math.nan
        parts.append(f"{d} run {r}: {got[d, r]:.3g} {unit} ({removed:.0%})")
    met = all(sum(ok[k] for k in runs if k[0] == d) >= need for d, need in runs_needed.items())
    return f"{variant} (share of the {worse} - {better} gap removed): " + "; ".join(parts), met


def _dataset_statistics(inputs: Inputs, dataset: str, minimums: Mapping[str, float]) -> Result:
    """The benchmark's statistics of `dataset` (its summary in `metrics/dataset.json`): each of `minimums` at least
    its value; not measured without the first of them (a missing other one reads NaN: not met)."""
    summary = (inputs.dataset_stats or {}).get(dataset, {}).get("summary", {})
    if next(iter(minimums)) not in summary:
        return f"not measured (no {dataset} input-pixel figures in the dataset statistics)", None
    got = {name: summary.get(name, math.nan) for name in minimums}
    return (", ".join(f"{name} {value:.3f}" for name, value in got.items()),
            bool(all(got[name] >= least for name, least in minimums.items())))


MEASURES: dict[str, Callable[..., Result]] = {
    "ratio": _ratio, "at_least": _at_least, "navigation": _navigation, "beats_on_runs": _beats_on_runs,
    "travel": _travel, "slam_branch": _slam_branch, "reference_floor": _reference_floor, "tracked": _tracked,
    "reference_gap": _reference_gap, "gap_recovered": _gap_recovered, "dataset_statistics": _dataset_statistics}
"""The measures a target names (`diffslam.results.targets.MEASURES`): each takes the `Inputs` and the target's
parameters as keyword arguments and returns its (measured text, met)."""


def measure(spec: TargetSpec, inputs: Inputs) -> Target:
    """The checklist line of the declared target `spec`, measured on `inputs`."""
    text, met = MEASURES[spec.measure](inputs, **spec.params)
    return Target(spec.section, spec.target.format_map(NAVIGATION_RULE), text, met, spec.required)


def checklist(tables: pd.DataFrame, records: pd.DataFrame,
              trajectories_dir: str | Path | None = None, dataset_stats: dict | None = None,
              slam_branch: dict | None = None) -> list[Target]:
    """Every declared target (`diffslam.results.targets.declared_targets`, in its order) with its measured values,
    from all tables' long forms (concatenated), all their per-seed records (concatenated), the navigation stage's
    KITTI-format trajectories under `trajectories_dir` (None: the targets on them are not measured), the
    benchmark's statistics (`metrics/dataset.json` as a dict; None: its targets are not measured) and the
    SLAM-branch check (`metrics/slam_branch.json` as a dict; None: not measured)."""
    inputs = Inputs(tables, records, trajectories_dir, dataset_stats, slam_branch)
    return [measure(spec, inputs) for spec in declared_targets()]


def checklist_frame(targets: list[Target]) -> pd.DataFrame:
    """The checklist as a table: section (its group), status (met / NOT MET / not measured; 'aim' lines marked), target,
    measured."""
    def status(t: Target) -> str:
        word = "not measured" if t.met is None else ("met" if t.met else "NOT MET")
        return word if t.required else f"{word} (aim)"

    return pd.DataFrame([(t.section, status(t), t.target, t.measured) for t in targets],
                        columns=["section", "status", "target", "measured"])


def checklist_from_files(tables_dir: str | Path = "tables", records_dir: str | Path = "metrics/records",
                         trajectories_dir: str | Path | None = None,
                         dataset_stats: str | Path | None = None,
                         slam_branch: str | Path | None = None) -> pd.DataFrame:
    """`checklist_frame` of every table CSV under `tables_dir`, the records beside each (`records_path`), the
    navigation trajectories under `trajectories_dir` (None: the targets on them not measured), the
    benchmark's statistics JSON `dataset_stats` and the SLAM-branch check's JSON `slam_branch` (None or absent:
    their targets not measured)."""
    stats = json.loads(Path(dataset_stats).read_text()) if dataset_stats and Path(dataset_stats).is_file() else None
    branch = json.loads(Path(slam_branch).read_text()) if slam_branch and Path(slam_branch).is_file() else None
    paths = sorted(Path(tables_dir).glob("*.csv"))
    tables = [load_table(p) for p in paths]
    records = [load_records(records_path(p, records_dir)) for p in paths if records_path(p, records_dir).is_file()]
    empty_t = pd.DataFrame(columns=["table", "dataset", "run", "metric", "variant", "mean"])
    empty_r = pd.DataFrame(columns=["table", "dataset", "run", "metric", "variant", "seed", "value"])
    return checklist_frame(checklist(pd.concat(tables, ignore_index=True) if tables else empty_t,
                                     pd.concat(records, ignore_index=True) if records else empty_r,
                                     trajectories_dir, stats, branch))
