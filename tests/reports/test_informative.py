"""Whether a table's baseline beats its references on the primary metric, the 'uninformative' verdict, the
secondary metrics reported beside it, and the checklist of the benchmark's and the models' targets."""

import numpy as np
import pandas as pd
import pytest

from diffslam.reports.informative import (
    navigation_checks,
    reference_comparisons,
    reference_summary,
    secondary_note,
    uninformative_reason,
)
from diffslam.reports.notebook import table_report
from diffslam.reports.paired import paired_differences, verdict
from diffslam.reports.readme import results_detail, results_markdown
from diffslam.reports.targets import checklist, checklist_frame, checklist_from_files
from diffslam.results.records import aggregate_seeds, write_results
from diffslam.results.tables import find_table

COLS = ["table", "dataset", "run", "metric", "variant", "seed", "value"]


def _records(rows):
    return pd.DataFrame(rows, columns=COLS)


def _chamfer(baseline, slam, references, table="table2", dataset="carla64", run="avg_9_14"):
    rows = [(table, dataset, run, "chamfer", "baseline", s, v) for s, v in enumerate(baseline)]
    rows += [(table, dataset, run, "chamfer", "slam", s, v) for s, v in enumerate(slam)]
    rows += [(table, dataset, run, "chamfer", name, 0, v) for name, v in references.items()]
    return _records(rows)


def test_reference_rows_have_one_seed_and_are_compared_by_mean():
    records = _chamfer([1.0, 1.2, 1.1], [0.9, 1.0, 1.0], {"copy_input": 0.5, "mean_scan": 3.0})
    table = aggregate_seeds(records)
    assert (table.loc[table["variant"].isin(["copy_input", "mean_scan"]), "n_seeds"] == 1).all()
    comparisons = reference_comparisons(table).set_index("reference")
    assert comparisons.loc["mean_scan", "beats"] and not comparisons.loc["copy_input", "beats"]
    assert comparisons.loc["copy_input", "baseline"] == pytest.approx(1.1)


def test_verdict_reads_uninformative_where_the_baseline_loses_to_a_reference():
    records = _chamfer([1.0, 1.2, 1.1], [0.5, 0.6, 0.55], {"copy_input": 0.5, "mean_scan": 3.0})
    table = aggregate_seeds(records)
    reason = uninformative_reason(table)
    assert reason == ("uninformative: the baseline does not beat copy_input on Chamfer distance "
                      "(carla64 run avg_9_14: baseline 1.1, copy_input 0.5)")
    text = verdict(paired_differences(records), "table2", reason)
    assert text.startswith("uninformative: the baseline does not beat copy_input")
    assert "holds" not in text and "not established" not in text
    informative = _chamfer([1.0, 1.2, 1.1], [0.5, 0.6, 0.55], {"copy_input": 2.0, "mean_scan": 3.0})
    assert uninformative_reason(aggregate_seeds(informative)) is None
    assert "holds" in verdict(paired_differences(informative), "table2", None)


def test_many_failing_cells_are_counted_not_listed():
    rows = [("tableA1", "carla64", run, "chamfer", variant, s, value) for run in ("09", "10", "11")
            for variant, value in (("baseline", 2.0), ("slam", 1.9)) for s in range(3)]
    rows += [("tableA1", "carla64", run, "chamfer", "copy_input", 0, 1.0) for run in ("09", "10", "11")]
    reason = uninformative_reason(aggregate_seeds(_records(rows)))
    assert reason == ("uninformative: the baseline does not beat copy_input on Chamfer distance "
                      "(in 3 cells, listed in the reference comparison)")


def _table1(precision_base, precision_ransac, mse_base=0.03, mse_ransac=0.25):
    rows = [("table1", "semantickitti", "test", "mse", "baseline", s, mse_base + 0.001 * s) for s in range(3)]
    rows += [("table1", "semantickitti", "test", "precision", "baseline", s, v) for s, v in enumerate(precision_base)]
    rows += [("table1", "semantickitti", "test", "mse", "ransac_plane", 0, mse_ransac),
             ("table1", "semantickitti", "test", "precision", "ransac_plane", 0, precision_ransac),
             ("table1", "semantickitti", "test", "frames", "baseline", 0, 10.0),
             ("table1", "semantickitti", "test", "frames", "ransac_plane", 0, 5.0)]
    return aggregate_seeds(_records(rows))


def test_only_the_primary_metric_decides_and_a_secondary_loss_is_reported_beside_it():
    """Table 1's case: precision 0.0009 below RANSAC's inside a seed spread of 0.007, MSE far below RANSAC's."""
    table = _table1([0.956, 0.963, 0.970], 0.9642)
    comparisons = reference_comparisons(table).set_index("metric")
    assert comparisons.loc["mse", "primary"] and not comparisons.loc["precision", "primary"]
    assert comparisons.loc["precision", "within_spread"] and comparisons.loc["precision", "trail"] > 0
    assert uninformative_reason(table) is None  # the MSE beats RANSAC's: informative
    note = secondary_note(table)
    assert note == ("Not decisive (a secondary metric): precision on semantickitti run test: baseline 0.963 against "
                    "ransac_plane's 0.9642 (within its seed std 0.007).")
    assert reference_summary(table) == "On MSE, the baseline beats ransac_plane in 1 of 1 cell(s). " + note
    beyond = secondary_note(_table1([0.900, 0.901, 0.902], 0.9642))
    assert "beyond its seed std 0.001" in beyond
    assert uninformative_reason(_table1([0.900, 0.901, 0.902], 0.9642)) is None  # still not decisive
    lost = uninformative_reason(_table1([0.97, 0.97, 0.97], 0.9, mse_base=0.3))  # the MSE loses: uninformative
    assert lost.startswith("uninformative: the baseline does not beat ransac_plane on MSE (semantickitti run test")
    assert "frames" not in lost and "precision" not in lost


def _poses(xs):
    poses = np.tile(np.eye(4), (len(xs), 1, 1))
    poses[:, 0, 3] = xs
    return poses


def _write_traj(path, poses):
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, poses[:, :3, :4].reshape(len(poses), 12))


def test_table3_rule_checks_length_and_ate_on_tracked_runs(tmp_path):
    folder = tmp_path / "carla64" / "1"
    _write_traj(folder / "ground_truth.txt", _poses(np.arange(11.0)))  # 10 m
    _write_traj(folder / "baseline_seed0.txt", _poses(np.arange(11.0) * 0.9))  # 9 m: within 20%
    _write_traj(folder / "baseline_seed1.txt", _poses(np.arange(11.0) * 0.3))  # 3 m: stood nearly still
    rows = [("table3", "carla64", "1", "ate", "dynamic_input", 0, 2.0), ("table3", "carla64", "1", "ate",
                                                                         "true_static", 0, 0.1)]
    good = _records(rows + [("table3", "carla64", "1", "ate", "baseline", 0, 0.5)])
    assert uninformative_reason(aggregate_seeds(good), good, tmp_path) is None
    checks = navigation_checks(aggregate_seeds(good), good, tmp_path)
    assert checks["length_ratio"].item() == pytest.approx(0.9) and checks["ate_limit"].item() == pytest.approx(2.0)
    short = _records(rows + [("table3", "carla64", "1", "ate", "baseline", 0, 0.5),
                             ("table3", "carla64", "1", "ate", "baseline", 1, 0.5)])
    reason = uninformative_reason(aggregate_seeds(short), short, tmp_path)
    assert reason.startswith("uninformative: the baseline does not beat dynamic_input on ATE") and "length" in reason
    far = _records(rows + [("table3", "carla64", "1", "ate", "baseline", 0, 2.1)])  # not below dynamic_input's 2.0
    assert "carla64 run 1: ATE 2.1 m against 2 m" in uninformative_reason(aggregate_seeds(far), far, tmp_path)
    untracked = _records([(*r[:6], 5.0) if r[4] == "true_static" else r for r in far.itertuples(index=False)])
    assert "on no run" in uninformative_reason(aggregate_seeds(untracked), untracked, tmp_path)


def test_table3_is_informative_when_the_baseline_beats_the_dynamic_input_on_most_runs(tmp_path):
    rows = []
    for run, base in (("0", 0.5), ("1", 0.5), ("2", 0.5), ("3", 3.0)):  # beaten on 3 of 4 runs
        folder = tmp_path / "carla64" / run
        _write_traj(folder / "ground_truth.txt", _poses(np.arange(11.0)))
        _write_traj(folder / "baseline_seed0.txt", _poses(np.arange(11.0)))
        rows += [("table3", "carla64", run, "ate", "dynamic_input", 0, 2.0),
                 ("table3", "carla64", run, "ate", "true_static", 0, 0.1),
                 ("table3", "carla64", run, "ate", "baseline", 0, base)]
    three = _records(rows)
    assert uninformative_reason(aggregate_seeds(three), three, tmp_path) is None
    half = _records([(*r[:6], 3.0) if r[2] == "2" and r[4] == "baseline" else r for r in rows])  # 2 of 4
    assert "carla64 run 2: ATE 3 m" in uninformative_reason(aggregate_seeds(half), half, tmp_path)


def test_readme_results_say_uninformative(outputs, tmp_path):
    tables, records = tmp_path / "tables", tmp_path / "records"
    write_results(_chamfer([1.0, 1.2, 1.1], [0.9, 1.0, 1.0], {"copy_input": 0.5, "mean_scan": 3.0}),
                  tables / "table2_dslr_chamfer.csv", records / "table2_dslr_chamfer.csv")
    line = next(line for line in results_markdown(tables, records, outputs / "metrics" / "trajectories").splitlines()
                if line.startswith("- **Table 2: DSLR**"))
    assert line == ("- **Table 2: DSLR**: uninformative: the baseline does not beat copy_input on "
                    "Chamfer distance; the SLAM loss's effect is not judged.")
    text = results_detail(tables, records, outputs / "metrics" / "trajectories")
    block = text.split("## Table 2: DSLR, Chamfer distance")[1].split("## Table A1")[0]
    assert "*Verdict:* uninformative: the baseline does not beat copy_input on Chamfer distance (carla64" in block
    assert "On Chamfer distance, the baseline beats copy_input in 0 of 1 cell(s), mean_scan in 1 of 1 cell(s)." in block


def _fake_tables():
    rows = []
    for seed, (a, b) in enumerate([(4.0, 6.0), (4.5, 5.0)]):
        rows += [("tableA2", "carla64", "09", "chamfer", "baseline", seed, a),
                 ("tableA2", "carla64", "10", "chamfer", "baseline", seed, b),
                 ("table2", "carla64", "avg_9_14", "chamfer", "baseline", seed, 3.0 + seed),
                 ("table1", "semantickitti", "test", "mse", "baseline", seed, 0.1),
                 ("table1", "semantickitti", "test", "miou", "baseline", seed, 0.9 + 0.02 * seed)]
    rows += [("tableA2", "carla64", "09", "chamfer", "mean_scan", 0, 10.0),
             ("tableA2", "carla64", "10", "chamfer", "mean_scan", 0, 10.0),
             ("tableA2", "carla64", "09", "chamfer", "pooled_code", 0, 8.0),
             ("tableA2", "carla64", "10", "chamfer", "pooled_code", 0, 8.0),
             ("table2", "carla64", "avg_9_14", "chamfer", "mean_scan", 0, 10.0),
             ("table2", "carla64", "avg_9_14", "chamfer", "copy_input", 0, 1.0),
             ("table1", "semantickitti", "test", "mse", "constant_elevation", 0, 0.3),
             ("table1", "semantickitti", "test", "mse", "ransac_plane", 0, 0.15),
             ("table1", "semantickitti", "test", "miou", "ransac_plane", 0, 0.91),
             ("table3", "carla64", "0", "ate", "true_static", 0, 0.4),
             ("table3", "carla64", "1", "ate", "true_static", 0, 1.5)]
    records = _records(rows)
    return aggregate_seeds(records), records


def test_checklist_measures_every_target_on_fake_tables():
    tables, records = _fake_tables()
    frame = checklist_frame(checklist(tables, records)).set_index("target")
    status = frame["status"]
    assert status["AE_lidar: Chamfer <= 0.5 x mean_scan on every test run"] == "NOT MET"  # run 10 seed 0: 0.6
    assert "carla64 10: 0.60, 0.50" in frame.loc["AE_lidar: Chamfer <= 0.5 x mean_scan on every test run",
                                                 "measured"]
    assert status["AE_lidar: Chamfer below pooled_code on every test run"] == "met"
    assert status["DSLR: Chamfer <= 0.5 x mean_scan on every dataset"] == "met"  # 0.3, 0.4
    assert status["GndNet: MSE <= 0.5 x constant_elevation"] == "met"  # 0.33
    assert status["GndNet: MSE below ransac_plane"] == "met"
    assert status["GndNet: IoU at least ransac_plane's"] == "NOT MET"  # seed 0: 0.90 < 0.91
    assert status["Ground: constant_elevation MSE >= 0.25 m²"] == "met"
    assert status["SLAM runs: frame-to-frame ICP on the true static scans ATE <= 1 m on every run"] == "NOT MET"
    assert status["DSLR: Chamfer below copy_input on every dataset"] == "NOT MET"  # 3.0 and 4.0 against 1.0
    assert status["DSLR: dynamic-region Chamfer <= 0.5 x copy_input's on every dataset"] == "not measured"
    assert status["aim: AE_lidar Chamfer <= 0.2 x mean_scan"] == "NOT MET (aim)"
    navigation = ("aim: frame-to-frame ICP on the baseline DSLR translations within 20% of the true length and ATE "
                  "below dynamic_input's, on every tracked run and seed")
    assert status[navigation] == "not measured (aim)"  # no trajectories folder given


def test_checklist_judges_table3_navigation_from_the_trajectories(tmp_path):
    folder = tmp_path / "carla64" / "1"
    _write_traj(folder / "ground_truth.txt", _poses(np.arange(11.0)))  # 10 m
    _write_traj(folder / "baseline_seed0.txt", _poses(np.arange(11.0) * 0.9))  # 9 m
    _write_traj(folder / "baseline_seed1.txt", _poses(np.arange(11.0) * 0.3))  # 3 m: stood nearly still
    rows = [("table3", "carla64", "1", "ate", "dynamic_input", 0, 0.6),
            ("table3", "carla64", "1", "ate", "true_static", 0, 0.1),
            ("table3", "carla64", "1", "ate", "baseline", 0, 0.5)]
    target = "aim: frame-to-frame ICP on the baseline DSLR translations"

    def line(records):
        frame = checklist_frame(checklist(aggregate_seeds(records), records, tmp_path))
        return frame[frame["target"].str.startswith(target)].iloc[0]

    good = line(_records(rows))
    assert good["status"] == "met (aim)" and "carla64 run 1: length 0.90 x, ATE 0.5 / 0.6 m" in good["measured"]
    short = line(_records(rows + [("table3", "carla64", "1", "ate", "baseline", 1, 0.5)]))
    assert short["status"] == "NOT MET (aim)" and "length 0.30 x" in short["measured"]


def test_checklist_reads_the_files_and_names_targets_it_cannot_measure(outputs, tmp_path):
    frame = checklist_from_files(outputs / "tables", outputs / "metrics" / "records",
                                 outputs / "metrics" / "trajectories", outputs / "metrics" / "dataset.json")
    assert len(frame) == 28
    unmeasured = frame.loc[frame["status"].str.startswith("not measured"), "target"]
    # the fake outputs hold no region-split Chamfer rows and no SLAM-branch check: only those are not measured
    assert len(unmeasured) == 6 and all("region" in t or "SLAM branch" in t for t in unmeasured)
    shares = frame.set_index("target")["measured"]
    assert shares["carla64 test frames: dynamic_pixel_share >= 0.1 and co_moving_share >= 0.3"] == (
        "dynamic_pixel_share 0.300, co_moving_share 0.600")
    assert frame.loc[frame["target"] == "GndNet: MSE below ransac_plane", "status"].item() == "met"
    rows = [("table2", "carla64", "avg_9_14", "chamfer", "baseline", s, 1.0) for s in range(2)]
    write_results(_records(rows), tmp_path / "tables" / "table2_dslr_chamfer.csv",
                  tmp_path / "records" / "table2_dslr_chamfer.csv")
    bare = checklist_from_files(tmp_path / "tables", tmp_path / "records")
    assert len(bare) == 28 and set(bare["status"]) == {"not measured", "not measured (aim)"}


def test_table_reports_state_the_reference_comparison(outputs, tmp_path):
    t1 = table_report(outputs / "tables/table1_gndnet.csv", outputs / "metrics/records/table1_gndnet.csv",
                      rows="variant")
    assert t1.verdict.startswith("MSE on semantickitti: ") and t1.verdict.endswith(
        "On MSE, the baseline beats constant_elevation in 1 of 1 cell(s), ransac_plane in 1 of 1 cell(s).")
    assert {"constant_elevation", "ransac_plane"} <= set(t1.layout.index)
    assert (t1.table.loc[t1.table["variant"].isin(["constant_elevation", "ransac_plane"]), "n_seeds"] == 1).all()
    t3 = table_report(outputs / "tables/table3_dslr_slam.csv", outputs / "metrics/records/table3_dslr_slam.csv",
                      trajectories_dir=outputs / "metrics/trajectories")
    assert "The frame-to-frame ICP tracks the true static scans" in t3.verdict
    write_results(_chamfer([1.0, 1.2, 1.1], [0.5, 0.6, 0.55], {"copy_input": 0.5, "mean_scan": 3.0}),
                  tmp_path / "t2.csv", tmp_path / "r2.csv")
    t2 = table_report(tmp_path / "t2.csv", tmp_path / "r2.csv")
    assert t2.verdict.startswith("uninformative: the baseline does not beat copy_input on Chamfer distance")
    assert t2.references.set_index("reference").loc["copy_input", "beats"] == False  # noqa: E712


def test_the_oracle_targets_ask_for_a_share_of_the_harm_on_every_run():
    from diffslam.experiments.dslr.tables import TARGETS
    from diffslam.reports.targets import Inputs, measure

    spec = next(t for t in TARGETS if t.target.startswith("Deleting the dynamic objects"))

    def judge(deleted: dict) -> tuple[str, bool | None]:
        rows = []
        for (dataset, run), ate in deleted.items():
            rows += [("table3", dataset, run, "ate", "dynamic_input", 4.3), ("table3", dataset, run, "ate",
                                                                            "true_static", 0.3),
                     ("table3", dataset, run, "ate", "oracle_delete", ate)]
        frame = pd.DataFrame(rows, columns=["table", "dataset", "run", "metric", "variant", "mean"])
        line = measure(spec, Inputs(frame, _records([])))
        return line.measured, line.met

    runs = {("carla64", r): 1.0 for r in "0123"} | {("ard16", "3"): 2.3}  # 2.3 m: exactly half of the 4 m gap
    text, met = judge(runs)
    assert met and "ard16 run 3: 2.3 m (50%)" in text and "carla64 run 0: 1 m (82%)" in text
    assert judge({**runs, ("carla64", "2"): 2.4})[1] is False  # one run recovers less than half
    assert judge({})[1] is None


def test_every_fixture_table_with_references_holds_them_with_one_seed(outputs):
    for path in sorted((outputs / "tables").glob("*.csv")):
        table = pd.read_csv(path, dtype={"run": str})
        name = table["table"].iloc[0]
        for reference in find_table(name).references:
            rows = table[table["variant"] == reference]
            assert len(rows) and (rows["n_seeds"] == 1).all() and rows["std"].isna().all(), (name, reference)


def test_the_dynamics_target_counts_runs_where_the_dynamic_input_drifts():
    from diffslam.experiments.dslr.tables import TARGETS
    from diffslam.reports.targets import Inputs, measure

    spec = next(t for t in TARGETS if t.target.startswith("Dynamics hurt odometry"))

    def judge(dynamic: dict) -> tuple[str, bool | None]:
        rows = []
        for (dataset, run), ate in dynamic.items():
            rows += [("table3", dataset, run, "ate", "dynamic_input", ate),
                     ("table3", dataset, run, "ate", "true_static", 0.3)]
        line = measure(spec, Inputs(pd.DataFrame(rows, columns=["table", "dataset", "run", "metric", "variant",
                                                                "mean"]), _records([])))
        return line.measured, line.met

    hurt = {("carla64", "0"): 1.2, ("carla64", "1"): 0.9, ("carla64", "2"): 2.0, ("carla64", "3"): 5.0,
            ("ard16", "3"): 1.0}
    text, met = judge(hurt)
    assert met and "carla64 run 3: 5 / 0.3 m" in text
    text, met = judge({**hurt, ("carla64", "1"): 0.7})  # 2.3 x but only 0.4 m more: not hurt, on one run of four
    assert not met
    assert judge({})[1] is None


def test_the_translator_targets_judge_every_seed_against_copy_input_and_the_seed_mean_against_the_dynamic_input():
    rows = []
    for seed, (dyn, sta, ate) in enumerate([(2.0, 1.5, 0.5), (2.4, 1.9, 0.8)]):
        rows += [("table2", "ard16", "3", "chamfer_dynamic", "baseline", seed, dyn),
                 ("table2", "ard16", "3", "chamfer_static", "baseline", seed, sta),
                 ("table3", "ard16", "3", "ate", "baseline", seed, ate)]
    rows += [("table2", "ard16", "3", "chamfer_dynamic", "copy_input", 0, 5.0),
             ("table2", "ard16", "3", "chamfer_static", "copy_input", 0, 1.0),
             ("table3", "ard16", "3", "ate", "dynamic_input", 0, 0.7)]
    records = _records(rows)
    frame = checklist_frame(checklist(aggregate_seeds(records), records)).set_index("target")
    status = frame["status"]
    assert status["DSLR: dynamic-region Chamfer <= 0.5 x copy_input's on every dataset"] == "met"  # 0.40, 0.48
    assert status["DSLR: static-region Chamfer <= 2 x copy_input's on every dataset"] == "met"  # 1.5, 1.9
    beat = next(t for t in frame.index if t.startswith("frame-to-frame ICP on the baseline DSLR translations: ATE"))
    assert status[beat] == "NOT MET"  # the seed mean 0.65 m beats the dynamic input's 0.7 m, but no carla64 runs
    assert "ard16 run 3: 0.65 / 0.7 m" in frame.loc[beat, "measured"]


def test_the_slam_branch_target_reads_each_model_s_output_medians():
    def branch(length):
        return {"models": {"dslr": {"median": {"output": {"length": 0.05, "heading_deg": 0.1},
                                               "target": {"length": 0.03, "heading_deg": 0.02}}},
                           "ae": {"median": {"output": {"length": length, "heading_deg": 0.2},
                                             "target": {"length": 0.9, "heading_deg": 0.2}}}}}

    tables, records = _fake_tables()
    target = "SLAM branch on every model's outputs: median step-length error <= 20%, heading <= 0.5 deg"

    def line(slam_branch):
        return checklist_frame(checklist(tables, records, slam_branch=slam_branch)).set_index("target").loc[target]

    assert line(branch(0.15))["status"] == "met"
    missed = line(branch(0.87))
    assert missed["status"] == "NOT MET" and "ae: outputs 87.0 %, 0.200 deg (targets 90.0 %" in missed["measured"]
    assert line(None)["status"] == "not measured"
