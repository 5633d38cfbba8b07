"""DSLR's tables, declared for the reports, the README's results block and the headline step
(`diffslam.experiments.declared` declares them in `diffslam.results.tables`): Table 2 (the Chamfer distance per
dataset), Table A1 (per run) and Table 3 (the ATE and RPE of two odometries on DSLR's translations: the primary
frame-to-frame ICP, `ate` / `rpe_trans` / `rpe_rot`, and KISS-ICP, `kiss_ate` / ...).

The paper's Table 3 caption says Chamfer though its columns are ATE / RPE; its values are kept as printed.
Table 3 has no reference predictor of DSLR's output to beat: it is judged by the navigation rule
(`reports.informative`), on the trajectories the navigation stage writes.

The targets in the overview's checklist (declared in `diffslam.results.targets`), the baseline's on every seed:
DSLR's Chamfer distance at most half the mean scan's on every dataset (Table 2); below the dynamic input's
(`copy_input`), its dynamic-region part at most half and its static-region part at most twice the dynamic
input's, on every dataset (Table 2) and every run (Table A1); the primary odometry on its translations (mean over
seeds) beats the dynamic input's ATE on most runs (`RUNS_NEEDED`) and travels close to the true length on every
run (Table 3). Aimed for: a fifth of the mean scan's Chamfer distance, the dynamic-region part at most twice
`oracle_fill`'s Chamfer distance, half of the dynamic input's ATE excess over the true static scans' removed on
every run, and the navigation rule on every tracked run. And the benchmark's, which DSLR's tables and input hold,
each on every SLAM run with the primary odometry: it tracks the true static scans, the dynamic objects hurt it
(`HARM_FACTOR`, `HARM_MARGIN_M`), deleting them with the labels as a mask recovers at least half of that harm and
replacing them by the true static pixels at least `FILL_RECOVERS` of it (Table 3); and the test frames of the range
images are dynamic enough and move with the ego (`metrics/dataset.json`).
"""

from __future__ import annotations

from diffslam.results.tables import TableSpec, paper_pairs
from diffslam.results.targets import TargetSpec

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
                   title="Table 3: odometry on DSLR's output (frame-to-frame ICP and KISS-ICP; ATE m, RPE m / deg)",
                   primary="ate",
                   paper=_table3_paper(), headline=True, rule="navigation")

TABLES = (TABLE2, TABLEA1, TABLE3)

RUNS_NEEDED = {"carla64": 3, "ard16": 1}
"""Table 3's runs per dataset on which the primary odometry on the translations must beat the dynamic input."""
EVERY_RUN = {"carla64": 4, "ard16": 1}
"""Table 3's SLAM runs per dataset: the benchmark's navigation targets hold on each."""
TRAVEL_TOLERANCE = 0.10
"""The primary odometry's travelled distance on the translations within this fraction of the true one."""
HARM_FACTOR, HARM_MARGIN_M = 2.0, 0.5
"""The dynamic objects hurt odometry: the primary odometry's ATE on the dynamic input at least this many times,
and this many metres more than, its ATE on the true static scans."""
DELETE_RECOVERS, FILL_RECOVERS, TRANSLATION_AIM = 0.5, 0.8, 0.5
"""The share of the harm (dynamic_input's ATE - true_static's) that `oracle_delete` and `oracle_fill` must remove on
every run, and that the baseline translations aim to."""
DYNAMIC_SHARES = {"carla64": (0.10, 0.30), "ard16": (0.06, 0.30)}
"""Dataset -> the least `dynamic_pixel_share` and `co_moving_share` of its test frames (`metrics/dataset.json`)."""


def _chamfer_ratio(section: str, target: str, table: str, where: str, metric: str, reference: str,
                   factor: float | None, required: bool = True, reference_metric: str | None = None) -> TargetSpec:
    return TargetSpec(section, target, "ratio", {"table": table, "metric": metric, "reference": reference,
                                                 "factor": factor, "where": where,
                                                 "reference_metric": reference_metric}, required)


def _recovers(section: str, target: str, variant: str, share: float, required: bool = True) -> TargetSpec:
    return TargetSpec(section, target, "gap_recovered",
                      {"table": "table3", "metric": "ate", "variant": variant, "worse": "dynamic_input",
                       "better": "true_static", "share": share, "runs_needed": EVERY_RUN, "unit": "m"}, required)


def _against_copy_input(table: str, where: str) -> tuple[TargetSpec, ...]:
    label = "every dataset" if where == "dataset" else "every run of Table A1"
    section = "translators, SLAM branch"
    return (_chamfer_ratio(section, f"DSLR: Chamfer below copy_input on {label}", table, where, "chamfer",
                           "copy_input", None),
            _chamfer_ratio(section, f"DSLR: dynamic-region Chamfer <= 0.5 x copy_input's on {label}", table, where,
                           "chamfer_dynamic", "copy_input", 0.5),
            _chamfer_ratio(section, f"DSLR: static-region Chamfer <= 2 x copy_input's on {label}", table, where,
                           "chamfer_static", "copy_input", 2.0))


TARGETS = (
    _chamfer_ratio("models learn", "DSLR: Chamfer <= 0.5 x mean_scan on every dataset", "table2", "dataset",
                   "chamfer", "mean_scan", 0.5),
    _chamfer_ratio("models learn", "aim: DSLR Chamfer <= 0.2 x mean_scan", "table2", "dataset", "chamfer",
                   "mean_scan", 0.2, required=False),
    TargetSpec("models learn", "aim: frame-to-frame ICP on the baseline DSLR translations within "
               "{length_tolerance:.0%} of the true length and ATE below dynamic_input's, on every tracked run and "
               "seed", "navigation",
               {"table": "table3"}, required=False),
    *_against_copy_input("table2", "dataset"),
    *_against_copy_input("tableA1", "run"),
    TargetSpec("translators, SLAM branch", "frame-to-frame ICP on the baseline DSLR translations: ATE (mean over "
               f"seeds) below dynamic_input's on >= {RUNS_NEEDED['carla64']} of 4 carla64 runs and on the ard16 run",
               "beats_on_runs", {"table": "table3", "metric": "ate", "reference": "dynamic_input",
                                 "runs_needed": RUNS_NEEDED, "unit": "m", "statistic": "mean"}),
    _recovers("translators, SLAM branch", "aim: the baseline DSLR translations remove >= "
              f"{TRANSLATION_AIM:.0%} of dynamic_input's ATE excess over true_static on every run", "baseline",
              TRANSLATION_AIM, required=False),
    TargetSpec("translators, SLAM branch", f"frame-to-frame ICP on the baseline DSLR translations travels within "
               f"{TRAVEL_TOLERANCE:.0%} of the true length on every run, every seed", "travel",
               {"table": "table3", "tolerance": TRAVEL_TOLERANCE}),
    _chamfer_ratio("translators, SLAM branch", "aim: DSLR dynamic-region Chamfer <= 2 x oracle_fill's Chamfer on "
                   "every dataset", "table2", "dataset", "chamfer_dynamic", "oracle_fill", 2.0, required=False,
                   reference_metric="chamfer"),
    TargetSpec("benchmark", "SLAM runs: frame-to-frame ICP on the true static scans ATE <= {tracked_ate_m:g} m on "
               "every run", "tracked", {"table": "table3", "metric": "ate", "reference": "true_static", "unit": "m"}),
    TargetSpec("benchmark", f"Dynamics hurt odometry: frame-to-frame ICP ATE on dynamic_input >= {HARM_FACTOR:g} x "
               f"and >= {HARM_MARGIN_M:g} m more than on true_static, on every run", "reference_gap",
               {"table": "table3", "metric": "ate", "worse": "dynamic_input", "better": "true_static",
                "factor": HARM_FACTOR, "margin": HARM_MARGIN_M, "runs_needed": EVERY_RUN, "unit": "m"}),
    _recovers("benchmark", f"Deleting the dynamic objects (labels as a mask) removes >= {DELETE_RECOVERS:.0%} of "
              "dynamic_input's ATE excess over true_static on every run", "oracle_delete", DELETE_RECOVERS),
    _recovers("benchmark", f"Filling them with the true static pixels removes >= {FILL_RECOVERS:.0%} of it on every "
              "run", "oracle_fill", FILL_RECOVERS),
    *(TargetSpec("benchmark", f"{dataset} test frames: dynamic_pixel_share >= {share:g} and co_moving_share >= "
                 f"{co_moving:g}", "dataset_statistics",
                 {"dataset": dataset, "minimums": {"dynamic_pixel_share": share, "co_moving_share": co_moving}})
      for dataset, (share, co_moving) in DYNAMIC_SHARES.items()),
)
"""DSLR's and the benchmark's targets in the overview's checklist, in their order there."""
