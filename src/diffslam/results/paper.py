"""The paper's reported numbers (Kumar et al., BMVC 2023), keyed as the project's long-form tables.

Key: (table, dataset, run, metric, variant) with variant "slam" (with the differentiable SLAM loss) or
"baseline" (without). Tables stand beside these; nothing here feeds back into a measurement.
Inconsistencies of the paper are kept as printed and noted in the reports: Table 4's "avg 9-14" values
are the means of runs 8-14; Table 3's caption says Chamfer though its columns are ATE/RPE.
"""

from __future__ import annotations

PaperKey = tuple[str, str, str, str, str]


def _pairs(table: str, dataset: str, run: str, metric: str, slam: float, baseline: float) -> dict:
    return {(table, dataset, run, metric, "slam"): slam, (table, dataset, run, metric, "baseline"): baseline}


def _build() -> dict[PaperKey, float]:
    out: dict[PaperKey, float] = {}
    t1 = {"mse": (0.72, 0.76), "miou": (0.81, 0.81), "precision": (0.83, 0.85), "recall": (0.97, 0.94),
          "frames": (6554, 6554)}
    for metric, (s, b) in t1.items():
        out |= _pairs("table1", "semantickitti", "test", metric, s, b)
    out |= _pairs("table2", "carla64", "avg_9_14", "chamfer", 6.96, 7.85)
    out |= _pairs("table2", "ard16", "3", "chamfer", 0.31, 0.34)
    out |= _pairs("table2", "kitti", "08", "chamfer", 5.00, 5.23)
    a1 = {"09": (4.15, 4.24), "10": (14.55, 16.24), "11": (6.22, 7.63), "12": (4.63, 4.45), "13": (6.62, 8.20),
          "14": (5.59, 6.31)}
    for run, (s, b) in a1.items():
        out |= _pairs("tableA1", "carla64", run, "chamfer", s, b)
    out |= _pairs("tableA1", "ard16", "3", "chamfer", 0.31, 0.34)
    out |= _pairs("tableA1", "kitti", "08", "chamfer", 5.00, 5.23)
    t3 = {("carla64", "0"): ((2.37, 0.440, 0.09), (4.73, 0.440, 0.11)),
          ("carla64", "1"): ((1.3, 0.400, 0.070), (2.9, 0.400, 0.070)),
          ("carla64", "2"): ((0.76, 0.567, 0.07), (1.36, 0.571, 0.15)),
          ("carla64", "3"): ((4.09, 0.399, 0.081), (4.4, 0.395, 0.104)),
          ("ard16", "3"): ((1.94, 4.81, 0.186), (2.05, 4.81, 0.188))}
    for (dataset, run), (s, b) in t3.items():
        for i, metric in enumerate(("ate", "rpe_trans", "rpe_rot")):
            out |= _pairs("table3", dataset, run, metric, s[i], b[i])
    out |= _pairs("table4", "carla64", "avg_9_14", "chamfer", 2.83, 3.03)
    a2 = {"08": (2.1, 2.28), "09": (1.58, 1.91), "10": (3.69, 4.57), "11": (3.01, 3.35), "12": (1.78, 1.31),
          "13": (3.11, 3.9), "14": (4.55, 3.92)}
    for run, (s, b) in a2.items():
        out |= _pairs("tableA2", "carla64", run, "chamfer", s, b)
    return out


PAPER: dict[PaperKey, float] = _build()


def paper_value(table: str, dataset: str, run: str, metric: str, variant: str) -> float | None:
    """The paper's number for one cell, or None where the paper has none."""
    return PAPER.get((table, dataset, run, metric, variant))
