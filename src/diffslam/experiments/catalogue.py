"""The built-in experiments, one entry each: GndNet, DSLR, AE_lidar and the check of their SLAM branches on their
outputs (`slam_branch`, an evaluation only, with no table of its own). A new experiment adds its entry to
`BUILT_IN` (with the import of its `tables` module).

Importing this module declares every experiment's tables in `diffslam.results.tables` (name, caption, primary
metric, references, the paper's values) and its targets in `diffslam.results.targets` (the overview's checklist:
group, wording, how measured), both from `<experiment>/tables.py`, which is all that the reports, the README's
results block and the headline step know of an experiment. It imports nothing else of the experiments (no
command, model or pipeline), so that a stage reading the declarations depends on the `tables` modules alone.
The command line imports each entry's `experiment` module (`diffslam.cli.experiment_commands`), which registers
the experiment's commands (`diffslam.experiments.common.registry`): its `train|evaluate|table|figures` groups.
"""

from __future__ import annotations

from types import ModuleType

from diffslam.experiments.ae import tables as ae
from diffslam.experiments.dslr import tables as dslr
from diffslam.experiments.gndnet import tables as gndnet
from diffslam.experiments.slam_branch import tables as slam_branch
from diffslam.results.tables import TableSpec, declare
from diffslam.results.targets import SECTIONS, TargetSpec, declare_targets

BUILT_IN: dict[str, ModuleType] = {"gndnet": gndnet, "dslr": dslr, "ae": ae, "slam_branch": slam_branch}
"""Experiment (its package under `diffslam.experiments`) -> its `tables` module, whose `TABLES` (in the README
block's order) and `TARGETS` are declared here."""


def _checklist() -> list[TargetSpec]:
    """Every experiment's targets in the checklist's order: by group (`diffslam.results.targets.SECTIONS`), each
    group's required targets before its aims, and within those in the catalogue's order."""
    targets = [spec for module in BUILT_IN.values() for spec in module.TARGETS]
    return [spec for section in SECTIONS for required in (True, False) for spec in targets
            if spec.section == section and spec.required == required]


TABLES: tuple[TableSpec, ...] = declare(*(spec for module in BUILT_IN.values() for spec in module.TABLES))
TARGETS: tuple[TargetSpec, ...] = declare_targets(*_checklist())
