"""The SLAM-branch check's declarations for the reports (`diffslam.experiments.declared` declares them): no table of
its own, and its target in the overview's checklist (declared in `diffslam.results.targets`): the SLAM branch's
odometry on every model's outputs within the accuracy targets (`metrics/slam_branch.json`, written by `check`).
"""

from __future__ import annotations

from diffslam.results.tables import TableSpec
from diffslam.results.targets import TargetSpec

TABLES: tuple[TableSpec, ...] = ()
"""An evaluation only: its result is `metrics/slam_branch.json`, not a table."""

LENGTH, HEADING_DEG = 0.20, 0.5
"""The accuracy target on a model's outputs: the median step-length error (a fraction of the true step length)
and the median heading error (degrees) at most these; the check (`check`) and the checklist read them here."""

TARGETS = (
    TargetSpec("translators, SLAM branch", f"SLAM branch on every model's outputs: median step-length error <= "
               f"{LENGTH:.0%}, heading <= {HEADING_DEG:g} deg", "slam_branch",
               {"length": LENGTH, "heading_deg": HEADING_DEG}),
)
"""The SLAM-branch check's target in the overview's checklist."""
