"""GndNet's table, declared for the reports, the README's results block and the headline step
(`diffslam.experiments.declared` declares it in `diffslam.results.tables`): Table 1, the paper's protocol on
SemanticKITTI's test split; and its targets in the overview's checklist (declared in `diffslam.results.targets`):
the baseline beats the constant elevation by half and the RANSAC plane, and the ground task is hard (the constant
elevation is far off)."""

from __future__ import annotations

from diffslam.results.tables import TableSpec, paper_pairs
from diffslam.results.targets import TargetSpec


def _table1_paper() -> dict:
    values = {"mse": (0.72, 0.76), "miou": (0.81, 0.81), "precision": (0.83, 0.85), "recall": (0.97, 0.94),
              "frames": (6554, 6554)}
    out: dict = {}
    for metric, (slam, baseline) in values.items():
        out |= paper_pairs("semantickitti", "test", metric, slam, baseline)
    return out


TABLE1 = TableSpec(name="table1", stem="table1_gndnet", title="Table 1: GndNet (MSE m², mIoU, precision, recall)",
                   primary="mse", references=("constant_elevation", "ransac_plane"), paper=_table1_paper(),
                   headline=True)
"""MSE (m²) of the elevation grid, mIoU, precision and recall of the ground segmentation, frames scored; the
references: the training frames' mean elevation and a RANSAC ground plane per scan."""

TABLES = (TABLE1,)

HARD_MSE_M2 = 0.25
"""The ground task is hard: the constant elevation's MSE (m²) at least this."""

TARGETS = (
    TargetSpec("models learn", "GndNet: MSE <= 0.5 x constant_elevation", "ratio",
               {"table": "table1", "metric": "mse", "reference": "constant_elevation", "factor": 0.5,
                "where": "dataset"}),
    TargetSpec("models learn", "GndNet: MSE below ransac_plane", "ratio",
               {"table": "table1", "metric": "mse", "reference": "ransac_plane", "factor": None, "where": "dataset"}),
    TargetSpec("models learn", "GndNet: IoU at least ransac_plane's", "at_least",
               {"table": "table1", "metric": "miou", "reference": "ransac_plane"}),
    TargetSpec("benchmark", f"Ground: constant_elevation MSE >= {HARD_MSE_M2:g} m²", "reference_floor",
               {"table": "table1", "metric": "mse", "reference": "constant_elevation", "minimum": HARD_MSE_M2,
                "unit": "m²"}),
)
"""GndNet's and the ground task's targets in the overview's checklist, the baseline's on every seed."""
