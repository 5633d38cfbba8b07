"""AE_lidar's tables, declared for the reports, the README's results block and the headline step
(`diffslam.experiments.declared` declares them in `diffslam.results.tables`): Table 4 (the Chamfer distance averaged
over CARLA-64's test runs) and Table A2 (per run); and its targets in the overview's checklist (declared in
`diffslam.results.targets`): the baseline's Chamfer distance on every test run of Table A2 at most half the mean
scan's and below the pooled code's (aimed for: a fifth and a quarter of the mean scan's).

The paper's Table 4 is labelled "avg 9-14" but its values (2.83 with the SLAM loss, 3.03 without) are the means
of runs 08-14; they are kept as printed, and the reports say so.
"""

from __future__ import annotations

from diffslam.results.tables import TableSpec, paper_pairs
from diffslam.results.targets import TargetSpec

REFERENCES = ("mean_scan", "pooled_code")
"""The training images' mean and each image pooled to the size of the model's code (`ae.model`)."""


def _tableA2_paper() -> dict:
    runs = {"08": (2.1, 2.28), "09": (1.58, 1.91), "10": (3.69, 4.57), "11": (3.01, 3.35), "12": (1.78, 1.31),
            "13": (3.11, 3.9), "14": (4.55, 3.92)}
    out: dict = {}
    for run, (slam, baseline) in runs.items():
        out |= paper_pairs("carla64", run, "chamfer", slam, baseline)
    return out


TABLE4 = TableSpec(name="table4", stem="table4_ae_chamfer", title="Table 4: AE_lidar, Chamfer distance",
                   primary="chamfer", references=REFERENCES,
                   paper=paper_pairs("carla64", "avg_9_14", "chamfer", 2.83, 3.03), headline=True)
TABLEA2 = TableSpec(name="tableA2", stem="tableA2_ae_chamfer_runs",
                    title="Table A2: AE_lidar, Chamfer distance per run", primary="chamfer", references=REFERENCES,
                    paper=_tableA2_paper())

TABLES = (TABLE4, TABLEA2)


def _below_mean_scan(section: str, target: str, factor: float, required: bool = True) -> TargetSpec:
    return TargetSpec(section, target, "ratio", {"table": "tableA2", "metric": "chamfer", "reference": "mean_scan",
                                                 "factor": factor, "where": "run"}, required)


TARGETS = (
    _below_mean_scan("models learn", "AE_lidar: Chamfer <= 0.5 x mean_scan on every test run", 0.5),
    TargetSpec("models learn", "AE_lidar: Chamfer below pooled_code on every test run", "ratio",
               {"table": "tableA2", "metric": "chamfer", "reference": "pooled_code", "factor": None, "where": "run"}),
    _below_mean_scan("models learn", "aim: AE_lidar Chamfer <= 0.2 x mean_scan", 0.2, required=False),
    _below_mean_scan("translators, SLAM branch", "aim: AE_lidar Chamfer <= 0.25 x mean_scan on every test run", 0.25,
                     required=False),
)
"""AE_lidar's targets in the overview's checklist, the baseline's on every seed."""
