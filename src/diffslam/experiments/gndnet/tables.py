"""GndNet's table, declared for the reports, the README's results block and the headline step (the experiments'
catalogue declares it in `diffslam.results.tables`): Table 1, the paper's protocol on SemanticKITTI's test split."""

from __future__ import annotations

from diffslam.results.tables import TableSpec, paper_pairs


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
