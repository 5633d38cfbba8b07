"""The numbers-only DVC views (headline metrics, trajectory CSVs) and the one-screen report summary."""

import json

import pandas as pd
import pytest

from diffslam.errors import DataError
from diffslam.reports.headline import headline_metrics, write_headline, write_trajectory_csvs
from diffslam.reports.summary import OUTCOME_COLOURS, outcome_of, report_summary, summary_rows
from diffslam.results.records import load_records, load_table


def _leaves(tree):
    for value in tree.values():
        yield from _leaves(value) if isinstance(value, dict) else [value]


def test_headline_is_numbers_only_with_every_variant_of_the_table(outputs, tmp_path):
    table = load_table(outputs / "tables" / "table3_dslr_slam.csv")
    headline = write_headline(outputs / "tables" / "table3_dslr_slam.csv",
                              outputs / "metrics" / "records" / "table3_dslr_slam.csv", tmp_path / "h.json")
    assert json.loads((tmp_path / "h.json").read_text()) == headline
    assert all(isinstance(v, float) for v in _leaves(headline))
    assert set(headline) == set(table["dataset"])
    for dataset, entry in headline.items():
        variants = set(table[table["dataset"] == dataset]["variant"])
        assert set(entry) == variants | {"diff"} and {"dynamic_input", "true_static"} <= variants
        ate = table[(table["dataset"] == dataset) & (table["metric"] == "ate")]
        assert entry["slam"] == pytest.approx(ate[ate["variant"] == "slam"]["mean"].mean(), rel=1e-5)


def test_headline_diff_is_the_mean_paired_difference_and_a_new_reference_appears(outputs):
    records = load_records(outputs / "metrics" / "records" / "table1_gndnet.csv")
    table = load_table(outputs / "tables" / "table1_gndnet.csv")
    table = table[table["variant"] != "ransac_plane"]  # the fixture's own row, replaced by a known value
    extra = table[table["variant"] == "baseline"].assign(variant="ransac_plane", mean=0.5)
    headline = headline_metrics(pd.concat([table, extra]), records)["semantickitti"]
    mse = records[records["metric"] == "mse"].pivot(index="seed", columns="variant", values="value")
    assert headline["diff"] == pytest.approx((mse["slam"] - mse["baseline"]).mean(), rel=1e-5)
    assert headline["ransac_plane"] == 0.5 and list(headline)[:2] == ["baseline", "slam"]


def test_headline_refuses_a_mixed_or_unknown_table(outputs):
    table = pd.concat([load_table(outputs / "tables" / f) for f in ("table1_gndnet.csv", "table4_ae_chamfer.csv")])
    with pytest.raises(DataError, match="one table"):
        headline_metrics(table, load_records(outputs / "metrics" / "records" / "table1_gndnet.csv"))


def test_trajectory_csvs_hold_the_positions(outputs, tmp_path):
    written = write_trajectory_csvs(outputs / "metrics" / "trajectories", tmp_path)
    gt = pd.read_csv(tmp_path / "carla64_0" / "ground_truth.csv")
    poses = sorted((outputs / "metrics" / "trajectories").glob("*/*/*.txt"))  # the primary odometry's (Figure 3)
    assert len(written) == len(poses) > 1 and list(gt.columns) == ["x", "y"]
    assert gt["x"].tolist() == pytest.approx(list(range(30)))
    with pytest.raises(DataError, match="no <dataset>"):
        write_trajectory_csvs(tmp_path / "empty", tmp_path / "out")


def test_summary_rows_carry_ours_beside_the_papers_and_the_outcome(outputs):
    records = load_records(outputs / "metrics" / "records" / "table1_gndnet.csv")
    rows = summary_rows(records)
    # `frames` has no better direction: no claim to check
    assert list(rows["claim"].str.extract(r"(?:lowers|raises) (\w+) ")[0]) == ["MSE", "mIoU", "precision", "recall"]
    mse = rows.iloc[0]
    assert mse["paper"] == "0.72 vs 0.76, Δ -0.04" and mse["claim"] == "SLAM loss lowers MSE (semantickitti)"
    means = records[records["metric"] == "mse"].groupby("variant")["value"].mean()
    assert mse["ours"].startswith(f"{means['slam']:.3g} vs {means['baseline']:.3g}")
    assert {outcome_of(v) for v in rows["verdict"]} <= set(OUTCOME_COLOURS)
    assert list(summary_rows(records, primary_only=True)["claim"]) == ["SLAM loss lowers MSE (semantickitti)"]


def test_summary_colours_each_row_by_its_verdict_and_keeps_the_long_verdicts(outputs):
    paths = [outputs / "metrics" / "records" / f"{t}.csv" for t in ("table1_gndnet", "table3_dslr_slam")]
    html, verdicts = report_summary(paths)
    rows = summary_rows(pd.concat([load_records(p) for p in paths]))
    assert html.count("<tr style='background:") == len(rows)
    for verdict in rows["verdict"]:
        assert OUTCOME_COLOURS[outcome_of(verdict)] in html
    # no trajectories given: Table 3's navigation rule cannot be checked, and its full verdict says so
    assert list(verdicts) == ["table1", "table3"] and verdicts["table1"].startswith("MSE on semantickitti: ")
    assert verdicts["table3"].startswith("uninformative: the navigation rule needs")
