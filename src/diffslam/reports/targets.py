"""The targets of the models and of the benchmark as a checklist of measured values, computed from the table files.

Two groups, named by what they check: "models learn" (each baseline beats the references by the stated margins,
so that a slam - baseline difference means something) and "benchmark" (the ground task is hard, KISS-ICP
tracks the true static scans). Each target is one line: what it asks, the values measured (per seed, run or
dataset, as the target is stated), and whether it is met. The inputs are the long-form tables and their
per-seed records as the pipeline writes them (`tables/*.csv`, `metrics/records/*.csv`); a target whose rows are
missing is listed as not measured rather than left out, so that the checklist always shows every target.

Must hold: AE_lidar Chamfer <= 0.5 x `mean_scan` and below `pooled_code` for every seed and test run (Table A2);
DSLR Chamfer <= 0.5 x `mean_scan` for every seed and dataset (Table 2); GndNet MSE <= 0.5 x
`constant_elevation` and below `ransac_plane`, IoU at least `ransac_plane`'s, for every seed (Table 1);
`constant_elevation` MSE >= 0.25 m^2; KISS-ICP on the true static scans ATE <= 1 m on every run (Table 3); the
dynamic objects hurt odometry: KISS-ICP's ATE on the dynamic input >= 2 x and >= 0.5 m more than on the true
static scans on at least 3 of the 4 CARLA-64 runs and on the ARD-16 run (Table 3); the models' input is dynamic
enough and moves with the ego (`metrics/dataset.json`, test frames: `dynamic_pixel_share` >= 0.10 on CARLA-64 and
>= 0.06 on ARD-16, `co_moving_share` >= 0.30 on both).
Translators and the SLAM branch (must hold, every seed): DSLR's Chamfer below `copy_input`'s on every dataset
(Table 2) and every run (Table A1), its dynamic-region part <= 0.5 x and its static-region part <= 2 x
`copy_input`'s; KISS-ICP on the baseline translations with ATE below `dynamic_input`'s on at least 3 of the 4
CARLA-64 runs and on the ARD-16 run, travelling within 10 % of the true length on every run (Table 3); the SLAM
branch's odometry on every model's outputs with a median step-length error <= 20 % and heading error <= 0.5 deg
(`metrics/slam_branch.json`). Aimed for: AE_lidar <= 0.25 x `mean_scan`; DSLR's dynamic-region Chamfer <= 2 x
`oracle_fill`'s Chamfer (its own dynamic part is 0 by construction).
Aimed for (reported, not required): AE_lidar and DSLR <= 0.2 x `mean_scan`; KISS-ICP
on the baseline DSLR translations within 20 % of the true length with ATE <= 3 x `dynamic_input` on every run
where it tracks the true static scans (Table 3; needs the navigation stage's trajectories).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from diffslam.reports.informative import ATE_FACTOR, LENGTH_TOLERANCE, TRACKED_ATE_M, navigation_checks
from diffslam.results.records import load_records, load_table, records_path


@dataclass(frozen=True)
class Target:
    """One checklist line: `met` is None when the rows it needs are missing (not measured)."""

    section: str
    target: str
    measured: str
    met: bool | None
    required: bool = True


def _reference(table: pd.DataFrame, name: str, variant: str, metric: str) -> dict[tuple[str, str], float]:
    rows = table[(table["table"] == name) & (table["variant"] == variant) & (table["metric"] == metric)]
    return {(str(r.dataset), str(r.run)): float(r.mean) for r in rows.itertuples()}


def _ratio_target(records: pd.DataFrame, table: pd.DataFrame, name: str, metric: str, reference: str,
                  factor: float | None, where: str, reference_metric: str | None = None) -> tuple[str, bool | None]:
    """Every baseline seed of every (dataset, run) of table `name`: value <= factor x reference (or, with
    `factor` None, value strictly below it); the reference's `reference_metric` (None: `metric` too).
    -> (measured text, met)."""
    refs = _reference(table, name, reference, reference_metric or metric)
    base = records[(records["table"] == name) & (records["variant"] == "baseline") & (records["metric"] == metric)]
    parts, met = [], []
    for (dataset, run), group in base.groupby(["dataset", "run"], sort=False):
        ref = refs.get((str(dataset), str(run)))
        if ref is None or not math.isfinite(ref) or ref == 0:
            continue
        ratios = [float(v) / ref for v in group.sort_values("seed")["value"]]
        ok = all(r <= factor for r in ratios) if factor is not None else all(r < 1 for r in ratios)
        met.append(ok)
        label = dataset if where == "dataset" else f"{dataset} {run}"
        parts.append(f"{label}: " + ", ".join(f"{r:.2f}" for r in ratios))
    if not met:
        return f"not measured (no baseline and {reference} rows in {name})", None
    return f"baseline / {reference} per seed: " + "; ".join(parts), all(met)


def _higher_target(records: pd.DataFrame, table: pd.DataFrame, name: str, metric: str,
                   reference: str) -> tuple[str, bool | None]:
    """Every baseline seed's `metric` is at least the reference's (higher is better)."""
    refs = _reference(table, name, reference, metric)
    base = records[(records["table"] == name) & (records["variant"] == "baseline") & (records["metric"] == metric)]
    parts, met = [], []
    for (dataset, run), group in base.groupby(["dataset", "run"], sort=False):
        ref = refs.get((str(dataset), str(run)))
        if ref is None:
            continue
        values = group.sort_values("seed")["value"].astype(float).tolist()
        met.append(all(v >= ref for v in values))
        parts.append(f"{dataset}: baseline " + ", ".join(f"{v:.3f}" for v in values) + f" against {ref:.3f}")
    if not met:
        return f"not measured (no baseline and {reference} rows in {name})", None
    return "; ".join(parts), all(met)


def checklist(tables: pd.DataFrame, records: pd.DataFrame,
              trajectories_dir: str | Path | None = None, dataset_stats: dict | None = None,
              slam_branch: dict | None = None) -> list[Target]:
    """Every target of the three groups with its measured values, from all tables' long forms
    (concatenated), all their per-seed records (concatenated), the navigation stage's KITTI-format
    trajectories under `trajectories_dir` (None: Table 3's travel targets are not measured), the benchmark's
    statistics (`metrics/dataset.json` as a dict; None: its targets are not measured) and the SLAM-branch
    check (`metrics/slam_branch.json` as a dict; None: not measured)."""
    out = []

    def add(section, target, result, required=True):
        out.append(Target(section, target, result[0], result[1], required))

    add("models learn", "AE_lidar: Chamfer <= 0.5 x mean_scan on every test run",
        _ratio_target(records, tables, "tableA2", "chamfer", "mean_scan", 0.5, "run"))
    add("models learn", "AE_lidar: Chamfer below pooled_code on every test run",
        _ratio_target(records, tables, "tableA2", "chamfer", "pooled_code", None, "run"))
    add("models learn", "DSLR: Chamfer <= 0.5 x mean_scan on every dataset",
        _ratio_target(records, tables, "table2", "chamfer", "mean_scan", 0.5, "dataset"))
    add("models learn", "GndNet: MSE <= 0.5 x constant_elevation",
        _ratio_target(records, tables, "table1", "mse", "constant_elevation", 0.5, "dataset"))
    add("models learn", "GndNet: MSE below ransac_plane",
        _ratio_target(records, tables, "table1", "mse", "ransac_plane", None, "dataset"))
    add("models learn", "GndNet: IoU at least ransac_plane's",
        _higher_target(records, tables, "table1", "miou", "ransac_plane"))
    add("models learn", "aim: AE_lidar Chamfer <= 0.2 x mean_scan",
        _ratio_target(records, tables, "tableA2", "chamfer", "mean_scan", 0.2, "run"), required=False)
    add("models learn", "aim: DSLR Chamfer <= 0.2 x mean_scan",
        _ratio_target(records, tables, "table2", "chamfer", "mean_scan", 0.2, "dataset"), required=False)
    add("models learn", f"aim: KISS-ICP on the baseline DSLR translations within {LENGTH_TOLERANCE:.0%} of the true "
        f"length and ATE <= {ATE_FACTOR:g} x dynamic_input, on every tracked run",
        _navigation_target(tables, records, trajectories_dir), required=False)
    section = "translators, SLAM branch"
    for name, where in (("table2", "dataset"), ("tableA1", "run")):
        label = "every dataset" if where == "dataset" else "every run of Table A1"
        add(section, f"DSLR: Chamfer below copy_input on {label}",
            _ratio_target(records, tables, name, "chamfer", "copy_input", None, where))
        add(section, f"DSLR: dynamic-region Chamfer <= 0.5 x copy_input's on {label}",
            _ratio_target(records, tables, name, "chamfer_dynamic", "copy_input", 0.5, where))
        add(section, f"DSLR: static-region Chamfer <= 2 x copy_input's on {label}",
            _ratio_target(records, tables, name, "chamfer_static", "copy_input", 2.0, where))
    add(section, f"KISS-ICP on the baseline DSLR translations: ATE below dynamic_input's on >= "
        f"{BEAT_RUNS_NEEDED['carla64']} of 4 carla64 runs and on the ard16 run, every seed",
        _beat_dynamic_target(records, tables))
    add(section, f"KISS-ICP on the baseline DSLR translations travels within {TRAVEL_TOLERANCE:.0%} of the true "
        "length on every run, every seed", _travel_target(tables, records, trajectories_dir))
    add(section, f"SLAM branch on every model's outputs: median step-length error <= {BRANCH_LENGTH:.0%}, "
        f"heading <= {BRANCH_HEADING_DEG:g} deg", _branch_target(slam_branch))
    add(section, "aim: AE_lidar Chamfer <= 0.25 x mean_scan on every test run",
        _ratio_target(records, tables, "tableA2", "chamfer", "mean_scan", 0.25, "run"), required=False)
    add(section, "aim: DSLR dynamic-region Chamfer <= 2 x oracle_fill's Chamfer on every dataset",
        _ratio_target(records, tables, "table2", "chamfer_dynamic", "oracle_fill", 2.0, "dataset", "chamfer"),
        required=False)
    add("benchmark", "Ground: constant_elevation MSE >= 0.25 m²", _constant_target(tables))
    add("benchmark", f"SLAM runs: KISS-ICP on the true static scans ATE <= {TRACKED_ATE_M:g} m on every run",
        _static_target(tables))
    add("benchmark", f"Dynamics hurt odometry: KISS-ICP ATE on dynamic_input >= {HARM_FACTOR:g} x and >= "
        f"{HARM_MARGIN_M:g} m more than on true_static, on >= 3 of 4 carla64 runs and on the ard16 run",
        _harm_target(tables))
    for dataset, (share, co_moving) in DYNAMIC_SHARES.items():
        add("benchmark", f"{dataset} test frames: dynamic_pixel_share >= {share:g} and co_moving_share >= "
            f"{co_moving:g}", _share_target(dataset_stats, dataset, share, co_moving))
    return out


HARM_FACTOR, HARM_MARGIN_M = 2.0, 0.5
BEAT_RUNS_NEEDED = {"carla64": 3, "ard16": 1}
"""Table 3 runs per set on which KISS-ICP on the translations must beat the dynamic input (every seed)."""
TRAVEL_TOLERANCE = 0.10
"""KISS-ICP's travelled distance on the translations within this fraction of the true one."""
BRANCH_LENGTH, BRANCH_HEADING_DEG = 0.20, 0.5
"""The SLAM branch's accuracy target on a model's outputs: median step-length error and heading error."""


def _beat_dynamic_target(records: pd.DataFrame, tables: pd.DataFrame) -> tuple[str, bool | None]:
    """Per Table 3 run: every baseline seed's ATE below the dynamic input's."""
    refs = _reference(tables, "table3", "dynamic_input", "ate")
    base = records[(records["table"] == "table3") & (records["variant"] == "baseline") & (records["metric"] == "ate")]
    beaten: dict[str, int] = {}
    parts = []
    for (dataset, run), group in base.groupby(["dataset", "run"], sort=False):
        ref = refs.get((str(dataset), str(run)))
        if ref is None:
            continue
        values = group.sort_values("seed")["value"].astype(float).tolist()
        beaten[str(dataset)] = beaten.get(str(dataset), 0) + all(v < ref for v in values)
        parts.append(f"{dataset} run {run}: " + ", ".join(f"{v:.3g}" for v in values) + f" / {ref:.3g} m")
    if not parts:
        return "not measured (no baseline and dynamic_input rows in table3)", None
    met = all(beaten.get(d, 0) >= need for d, need in BEAT_RUNS_NEEDED.items())
    return "baseline ATE per seed / dynamic_input's: " + "; ".join(parts), met


def _travel_target(tables: pd.DataFrame, records: pd.DataFrame,
                   trajectories_dir: str | Path | None) -> tuple[str, bool | None]:
    """KISS-ICP's length on the baseline translations over the true length, per run and seed (every run)."""
    if trajectories_dir is None or records[records["table"] == "table3"].empty:
        return "not measured (no table3 records or no trajectories folder)", None
    checks = navigation_checks(tables, records, trajectories_dir)  # a run KISS-ICP cannot track: NaN, not met
    if checks.empty or checks["length_ratio"].isna().all():
        return "not measured (no baseline trajectories)", None
    parts = [f"{d} run {r}: " + ", ".join(f"{c.length_ratio:.2f}" for c in group.sort_values("seed").itertuples())
             for (d, r), group in checks.groupby(["dataset", "run"], sort=False)]
    ok = ((checks["length_ratio"] - 1).abs() <= TRAVEL_TOLERANCE).all()
    return "length / true length per seed: " + "; ".join(parts), bool(ok)


def _branch_target(slam_branch: dict | None) -> tuple[str, bool | None]:
    models = (slam_branch or {}).get("models", {})
    if not models:
        return "not measured (no SLAM-branch check)", None
    parts, met = [], []
    for model, entry in models.items():
        m = entry["median"]["output"]
        length, heading = m.get("length"), m.get("heading_deg")
        ok = length is not None and heading is not None and length <= BRANCH_LENGTH and heading <= BRANCH_HEADING_DEG
        met.append(ok)
        target = entry["median"]["target"]
        parts.append(f"{model}: outputs {_pct(length)}, {_deg(heading)} (targets {_pct(target.get('length'))}, "
                     f"{_deg(target.get('heading_deg'))})")
    return "; ".join(parts), all(met)


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} %"


def _deg(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3f} deg"
HARM_RUNS_NEEDED = {"carla64": 3, "ard16": 1}
DYNAMIC_SHARES = {"carla64": (0.10, 0.30), "ard16": (0.06, 0.30)}


def _harm_target(tables: pd.DataFrame) -> tuple[str, bool | None]:
    """KISS-ICP's ATE on the dynamic input against the true static scans, per Table 3 run."""
    dynamic = _reference(tables, "table3", "dynamic_input", "ate")
    static = _reference(tables, "table3", "true_static", "ate")
    runs = [key for key in dynamic if key in static]
    if not runs:
        return "not measured (no dynamic_input and true_static rows in table3)", None
    hurt = {key: dynamic[key] >= HARM_FACTOR * static[key] and dynamic[key] >= static[key] + HARM_MARGIN_M
            for key in runs}
    text = "; ".join(f"{d} run {r}: {dynamic[d, r]:.3g} / {static[d, r]:.3g} m" for d, r in runs)
    met = all(sum(hurt[k] for k in runs if k[0] == d) >= need for d, need in HARM_RUNS_NEEDED.items())
    return text, met


def _share_target(stats: dict | None, dataset: str, share: float, co_moving: float) -> tuple[str, bool | None]:
    summary = (stats or {}).get(dataset, {}).get("summary", {})
    if "dynamic_pixel_share" not in summary:
        return f"not measured (no {dataset} input-pixel figures in the dataset statistics)", None
    got, co = summary["dynamic_pixel_share"], summary.get("co_moving_share", math.nan)
    return f"dynamic_pixel_share {got:.3f}, co_moving_share {co:.3f}", bool(got >= share and co >= co_moving)


def _constant_target(tables: pd.DataFrame) -> tuple[str, bool | None]:
    refs = _reference(tables, "table1", "constant_elevation", "mse")
    if not refs:
        return "not measured (no constant_elevation row in table1)", None
    return "; ".join(f"{d}: {v:.4g} m²" for (d, _), v in refs.items()), all(v >= 0.25 for v in refs.values())


def _navigation_target(tables: pd.DataFrame, records: pd.DataFrame,
                       trajectories_dir: str | Path | None) -> tuple[str, bool | None]:
    """Table 3's rule (`informative.navigation_checks`) per tracked run and baseline seed."""
    if trajectories_dir is None or records[records["table"] == "table3"].empty:
        return "not measured (no table3 records or no trajectories folder)", None
    checks = navigation_checks(tables, records, trajectories_dir)
    tracked = checks[checks["tracked"]]
    if tracked.empty:
        return "not measured (KISS-ICP tracks the true static scans on no run)", None
    parts = [f"{d} run {r}: " + ", ".join(f"length {c.length_ratio:.2f} x, ATE {c.ate:.3g} / {c.ate_limit:.3g} m"
                                          for c in group.sort_values("seed").itertuples())
             for (d, r), group in tracked.groupby(["dataset", "run"], sort=False)]
    return "per seed: " + "; ".join(parts), bool(tracked["ok"].all())


def _static_target(tables: pd.DataFrame) -> tuple[str, bool | None]:
    refs = _reference(tables, "table3", "true_static", "ate")
    if not refs:
        return "not measured (no true_static rows in table3)", None
    text = "; ".join(f"{d} run {r}: {v:.3g} m" for (d, r), v in refs.items())
    return text, all(v <= TRACKED_ATE_M for v in refs.values())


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
    navigation trajectories under `trajectories_dir` (None: Table 3's travel targets not measured), the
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
