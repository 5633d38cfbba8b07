"""The built-in experiments, one entry each: GndNet, DSLR, AE_lidar and the check of their SLAM branches on their
outputs (`slam_branch`, an evaluation only, with no table of its own). A new experiment adds its entry to
`BUILT_IN` (with the import of its `tables` module).

Importing this module declares every experiment's tables in `diffslam.results.tables` (name, caption, primary
metric, references, the paper's values: `<experiment>/tables.py`), which is all that the reports, the README's
results block and the headline step know of an experiment. It imports nothing else of the experiments (no
command, model or pipeline), so that a stage reading the declarations depends on the `tables` modules alone.
The command line imports each entry's `experiment` module (`diffslam.cli.experiment_commands`), which registers
the experiment's commands (`diffslam.experiments.common.registry`): its `train|evaluate|table|figures` groups.
"""

from __future__ import annotations

from diffslam.experiments.ae import tables as ae
from diffslam.experiments.dslr import tables as dslr
from diffslam.experiments.gndnet import tables as gndnet
from diffslam.results.tables import TableSpec, declare

BUILT_IN: dict[str, tuple[TableSpec, ...]] = {"gndnet": gndnet.TABLES, "dslr": dslr.TABLES, "ae": ae.TABLES,
                                              "slam_branch": ()}
"""Experiment (its package under `diffslam.experiments`) -> the tables it declares, in the README block's order."""

TABLES = declare(*(spec for specs in BUILT_IN.values() for spec in specs))

