"""DSLR's tables, declared for the reports, the README's results block and the headline step (the experiments'
catalogue declares them in `diffslam.results.tables`): Table 2 (the Chamfer distance per dataset), Table A1
(per run) and Table 3 (KISS-ICP's ATE and RPE on DSLR's translations).

The paper's Table 3 caption says Chamfer though its columns are ATE / RPE; its values are kept as printed.
Table 3 has no reference predictor of DSLR's output to beat: it is judged by the navigation rule
(`reports.informative`), on the trajectories the navigation stage writes.
"""

from __future__ import annotations

from diffslam.results.tables import TableSpec, paper_pairs

REFERENCES = ("copy_input", "mean_scan")
"""The dynamic input itself and the training images' mean: what a translation must beat."""


def _chamfer_per_dataset() -> dict:
    return (paper_pairs("carla64", "avg_9_14", "chamfer", 6.96, 7.85) | paper_pairs("ard16", "3", "chamfer", 0.31, 0.34)
            | paper_pairs("kitti", "08", "chamfer", 5.00, 5.23))


def _tableA1_paper() -> dict:
    runs = {"09": (4.15, 4.24), "10": (14.55, 16.24), "11": (6.22, 7.63), "12": (4.63, 4.45), "13": (6.62, 8.20),
            "14": (5.59, 6.31)}
    out: dict = {}
    for run, (slam, baseline) in runs.items():
        out |= paper_pairs("carla64", run, "chamfer", slam, baseline)
    return out | paper_pairs("ard16", "3", "chamfer", 0.31, 0.34) | paper_pairs("kitti", "08", "chamfer", 5.00, 5.23)


def _table3_paper() -> dict:
    runs = {("carla64", "0"): ((2.37, 0.440, 0.09), (4.73, 0.440, 0.11)),
            ("carla64", "1"): ((1.3, 0.400, 0.070), (2.9, 0.400, 0.070)),
            ("carla64", "2"): ((0.76, 0.567, 0.07), (1.36, 0.571, 0.15)),
            ("carla64", "3"): ((4.09, 0.399, 0.081), (4.4, 0.395, 0.104)),
            ("ard16", "3"): ((1.94, 4.81, 0.186), (2.05, 4.81, 0.188))}
    out: dict = {}
    for (dataset, run), (slam, baseline) in runs.items():
        for i, metric in enumerate(("ate", "rpe_trans", "rpe_rot")):
            out |= paper_pairs(dataset, run, metric, slam[i], baseline[i])
    return out


TABLE2 = TableSpec(name="table2", stem="table2_dslr_chamfer", title="Table 2: DSLR, Chamfer distance",
                   primary="chamfer", references=REFERENCES, paper=_chamfer_per_dataset(), headline=True)
TABLEA1 = TableSpec(name="tableA1", stem="tableA1_dslr_chamfer_runs",
                    title="Table A1: DSLR, Chamfer distance per run", primary="chamfer", references=REFERENCES,
                    paper=_tableA1_paper())
TABLE3 = TableSpec(name="table3", stem="table3_dslr_slam",
                   title="Table 3: KISS-ICP on DSLR's output (ATE m, RPE m / deg)", primary="ate",
                   paper=_table3_paper(), headline=True, rule="navigation")

TABLES = (TABLE2, TABLEA1, TABLE3)
