"""What every table notebook shows, in one call each: the paper's layout, the paired differences, the verdict.

Kept here (not in the notebooks) so that the notebooks stay a few cells long and the logic is tested.
Figure inputs that a pipeline stage may not have produced (e.g. no trajectories for a profile without
SLAM runs) are reported in the notebook as missing rather than silently skipped.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.reports.informative import reference_comparisons, reference_summary, uninformative_reason
from diffslam.reports.layout import paper_layout
from diffslam.reports.load import load_curves, load_kitti_poses
from diffslam.reports.paired import paired_differences, verdict
from diffslam.results.records import load_records, load_table

SLAM_FLAGS = ("slam_on", "slam", "slam_epoch", "with_slam")


@dataclass(frozen=True)
class TableReport:
    """One table's report: the long-form table, its layout like the paper's, paired differences, verdict, and
    the baseline against each reference row (`informative.reference_comparisons`)."""

    table: pd.DataFrame
    layout: pd.DataFrame
    differences: pd.DataFrame
    verdict: str
    references: pd.DataFrame


def table_report(table_path: str | Path, records_path: str | Path, rows: str = "dataset_run",
                 metrics: list[str] | None = None, trajectories_dir: str | Path | None = None) -> TableReport:
    """Read a table and its per-seed records and compute everything its notebook shows. The verdict is
    "uninformative" where the baseline does not beat a reference (`informative`) and ends with how the baseline
    fares against each reference; Table 3's rule reads the trajectories under `trajectories_dir`."""
    table = load_table(table_path)
    name = str(table["table"].iloc[0])
    records = load_records(records_path)
    differences = paired_differences(records)
    differences = differences[differences["table"] == name].reset_index(drop=True)
    reason = uninformative_reason(table, records, trajectories_dir)
    return TableReport(table, paper_layout(table, rows=rows, metrics=metrics), differences,
                       f"{verdict(differences, name, reason)} {reference_summary(table, records, trajectories_dir)}",
                       reference_comparisons(table))


def find_curves(curves_dir: str | Path) -> dict[str, pd.DataFrame]:
    """Every per-epoch curve CSV under `curves_dir`, keyed by its path relative to it (without suffix)."""
    root = Path(curves_dir)
    return {str(p.relative_to(root).with_suffix("")): load_curves(p) for p in sorted(root.rglob("*.csv"))}


def slam_flag(frame: pd.DataFrame) -> str | None:
    """The column of a curve frame that marks SLAM epochs, or None."""
    return next((c for c in SLAM_FLAGS if c in frame.columns), None)


def loss_terms(curves: dict[str, pd.DataFrame]) -> list[str]:
    """The loss columns (names starting with 'loss') that any curve holds, in order of appearance."""
    terms: dict[str, None] = {}
    for frame in curves.values():
        terms.update((c, None) for c in frame.columns if c.startswith("loss"))
    return list(terms)


def find_trajectories(root: str | Path) -> dict[str, dict[str, np.ndarray]]:
    """KITTI pose files under `root`, grouped by folder: {folder: {file stem: (N, 4, 4) poses}}.

    Within a folder the ground truth (a stem starting with 'gt' or 'ground') comes first; a folder without one
    (a second odometry's, e.g. `carla64/0/kiss_icp`) borrows its parent folder's.
    """
    groups: dict[str, dict[str, np.ndarray]] = {}
    for path in sorted(Path(root).rglob("*.txt")):
        groups.setdefault(str(path.parent.relative_to(root)), {})[path.stem] = load_kitti_poses(path)

    def is_truth(stem: str) -> bool:
        return stem.lower().startswith(("gt", "ground"))

    for name, paths in groups.items():
        if not any(map(is_truth, paths)):
            parent = groups.get(str(Path(name).parent), {})
            paths = {stem: poses for stem, poses in parent.items() if is_truth(stem)} | paths
        first = sorted(paths, key=lambda stem: not is_truth(stem))
        groups[name] = {stem: paths[stem] for stem in first}
    return groups
