"""Report helpers: reading result files, paired intervals, the computed verdict, the paper's layout, figures."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from diffslam.errors import DataError
from diffslam.reports import (
    claim_outcome,
    load_kitti_poses,
    load_records,
    load_table,
    paired_differences,
    paper_layout,
    plots,
    verdict,
)
from diffslam.reports.paired import minimum_detectable_difference
from diffslam.reports.tables import write_results

COLS = ["table", "dataset", "run", "metric", "variant", "seed", "value"]


def _records(rows):
    return pd.DataFrame(rows, columns=COLS)


def test_paired_interval_matches_t_formula():
    slam = [1.0, 1.2, 0.9, 1.1]
    base = [1.5, 1.6, 1.4, 1.7]
    rows = [("tableA1", "carla64", run, "chamfer", "slam", seed, slam[2 * i + seed])
            for i, run in enumerate(["09", "10"]) for seed in (0, 1)]
    rows += [("tableA1", "carla64", run, "chamfer", "baseline", seed, base[2 * i + seed])
             for i, run in enumerate(["09", "10"]) for seed in (0, 1)]
    diff = paired_differences(_records(rows)).iloc[0]
    d = np.array(slam) - np.array(base)
    half = stats.t.ppf(0.975, 3) * d.std(ddof=1) / 2.0
    assert diff["n_pairs"] == 4 and diff["runs"] == "09,10"
    assert math.isclose(diff["mean_diff"], d.mean()) and math.isclose(diff["ci_high"], d.mean() + half)
    assert math.isclose(diff["paper_diff"], ((4.15 - 4.24) + (14.55 - 16.24)) / 2)
    assert diff["outcome"] == "holds"
    assert math.isclose(diff["sd_diff"], d.std(ddof=1))
    assert math.isclose(diff["mde"], minimum_detectable_difference(d.std(ddof=1), 4))
    relative = ((4.15 - 4.24) / 4.24 + (14.55 - 16.24) / 16.24) / 2
    assert math.isclose(diff["paper_relative"], relative)
    assert math.isclose(diff["paper_at_our_scale"], relative * np.mean(base))
    assert diff["detectable"] == (abs(diff["paper_at_our_scale"]) >= diff["mde"])
    assert diff["detectable_absolute"] == (abs(diff["paper_diff"]) >= diff["mde"])


def test_minimum_detectable_difference_known_values():
    """Paired t-test, 80% power, 5% two-sided: d = 0.5 needs 34 pairs (Cohen's tables); large n tends to the
    normal formula (z_0.975 + z_0.8) sd / sqrt(n); it scales with sd; undefined below two pairs."""
    assert minimum_detectable_difference(1.0, 34) < 0.5 < minimum_detectable_difference(1.0, 33)
    normal = (stats.norm.ppf(0.975) + stats.norm.ppf(0.8)) / math.sqrt(5000)
    assert math.isclose(minimum_detectable_difference(1.0, 5000), normal, rel_tol=1e-3)
    assert math.isclose(minimum_detectable_difference(0.033, 10), 0.033 * minimum_detectable_difference(1.0, 10))
    assert minimum_detectable_difference(1.0, 3) > 5.6 / math.sqrt(3)  # far above the normal formula at few pairs
    assert math.isnan(minimum_detectable_difference(1.0, 1)) and minimum_detectable_difference(0.0, 5) == 0.0


@pytest.mark.parametrize("n", [2, 5])
def test_minimum_detectable_difference_has_80_percent_power_by_simulation(n):
    """Independent check: paired t-tests simulated at a true difference of the MDE reject in 80% of cases."""
    mde = minimum_detectable_difference(1.0, n)
    d = np.random.default_rng(n).normal(mde, 1.0, size=(40000, n))
    t = d.mean(axis=1) / (d.std(axis=1, ddof=1) / math.sqrt(n))
    rejected = np.abs(t) > stats.t.ppf(0.975, n - 1)
    assert abs(rejected.mean() - 0.8) < 0.01


def test_verdict_says_when_the_design_cannot_detect_the_papers_effect():
    """Table 1's claimed MSE change is 0.72 - 0.76 = -0.04, -5.3 %: on our baseline of 0.12 that is -0.0063.
    With a spread of 0.05 over 3 pairs neither reading is detectable; with 0.005 the absolute one is (MDE
    0.016 < 0.04) but not the relative one; with 0.0005 both are (MDE 0.0016)."""
    def differences(spread):
        slam = [0.10 - spread, 0.10, 0.10 + spread]
        out = [("table1", "semantickitti", "test", "mse", "slam", s, v) for s, v in enumerate(slam)]
        return paired_differences(_records(out + [("table1", "semantickitti", "test", "mse", "baseline", s, 0.12)
                                                  for s in range(3)]))

    wide = differences(0.05).iloc[0]
    assert math.isclose(wide["paper_diff"], 0.72 - 0.76) and not wide["detectable"]
    assert math.isclose(wide["paper_at_our_scale"], (0.72 - 0.76) / 0.76 * 0.12)
    assert not wide["detectable_absolute"]
    assert "cannot detect an effect of the paper's relative size" in verdict(differences(0.05), "table1")
    middle = differences(0.005)
    assert middle.iloc[0]["detectable_absolute"] and not middle.iloc[0]["detectable"]
    assert "cannot detect an effect of the paper's relative size" in verdict(middle, "table1")
    narrow = verdict(differences(0.0005), "table1")
    assert "an effect of the paper's relative size is detectable" in narrow
    assert "smallest difference these 3 pairs" in narrow and "its relative change -5.3 % of our baseline" in narrow
    # it holds here (-0.02 against the paper's -0.0063 at our scale), and the verdict says how large it is
    assert "it holds" in narrow and "the measured difference is 317 % of the paper's relative effect" in narrow
    assert "the measured difference is" not in verdict(differences(0.05), "table1")  # not established: no size


def test_verdict_gives_a_tiny_established_effect_its_size_beside_the_papers():
    """Table 4's situation: an interval that excludes zero for 0.5 % of the paper's relative improvement."""
    rows = [("table4", "carla64", "avg_9_14", "chamfer", "baseline", s, 9.0) for s in range(3)]
    rows += [("table4", "carla64", "avg_9_14", "chamfer", "slam", s, 9.0 - d)
             for s, d in enumerate((0.0029, 0.003, 0.0031))]
    row = paired_differences(_records(rows)).iloc[0]
    assert row["outcome"] == "holds"
    share = 100 * row["mean_diff"] / row["paper_at_our_scale"]
    assert 0.1 < share < 1.0
    assert f"the measured difference is {share:.3g} % of the paper's relative effect at our scale" in verdict(
        paired_differences(_records(rows)), "table4")


def test_unpaired_records_are_left_out():
    rows = [("table3", "carla64", "0", "ate", "slam", 0, 1.0), ("table3", "carla64", "0", "ate", "baseline", 1, 2.0),
            ("table3", "carla64", "0", "ate", "dynamic_input", 0, 9.0)]
    assert paired_differences(_records(rows)).empty


@pytest.mark.parametrize(("low", "high", "lower", "expected"), [
    (-2.0, -1.0, True, "holds"), (1.0, 2.0, True, "contradicted"), (-1.0, 1.0, True, "not established"),
    (1.0, 2.0, False, "holds"), (-2.0, -1.0, False, "contradicted"), (math.nan, math.nan, True, "untestable"),
    (-2.0, -1.0, None, "untestable")])
def test_claim_outcome(low, high, lower, expected):
    assert claim_outcome(low, high, lower) == expected


def test_verdict_is_computed_from_the_numbers():
    def rows(slam_values):
        out = [("table1", "semantickitti", "test", "miou", "slam", s, v) for s, v in enumerate(slam_values)]
        return out + [("table1", "semantickitti", "test", "miou", "baseline", s, 0.5) for s in range(3)]

    better = verdict(paired_differences(_records(rows([0.6, 0.62, 0.61]))), "table1")
    worse = verdict(paired_differences(_records(rows([0.4, 0.42, 0.41]))), "table1")
    mixed = verdict(paired_differences(_records(rows([0.4, 0.6, 0.5]))), "table1")
    assert "results of table1 holds for 1 of the 1 metric(s)" in better and "it holds" in better
    assert "is contradicted for 1 of the 1" in worse and "holds for" not in worse
    assert "not established" in mixed
    assert "cannot be tested" in verdict(paired_differences(_records(rows([0.6]))[:2]), "table1")


def test_layout_places_paper_beside_ours(tmp_path):
    rows = [("table3", "carla64", run, metric, variant, seed, 1.0 + seed)
            for run in ("0", "1") for metric in ("ate", "rpe_rot")
            for variant in ("slam", "baseline", "true_static") for seed in (0, 1)]
    table = write_results(_records(rows), tmp_path / "t.csv", tmp_path / "r.csv")
    out = paper_layout(table)
    assert list(out.index) == [("carla64", "0"), ("carla64", "1")]
    assert ("ate", "slam (paper)") in out.columns and ("ate", "true_static (paper)") not in out.columns
    assert out.loc[("carla64", "0"), ("ate", "slam (paper)")] == 2.37
    assert out.loc[("carla64", "0"), ("ate", "slam")] == "1.5 ± 0.71 (n=2)"
    by_variant = paper_layout(table[table.run == "0"], rows="variant", metrics=["ate"])
    assert list(by_variant.index) == ["baseline", "slam", "true_static"]


def test_readers_name_the_file(tmp_path):
    with pytest.raises(DataError, match="absent.csv: no such file"):
        load_table(tmp_path / "absent.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("table,dataset\nx,y\n")
    with pytest.raises(DataError, match=r"bad.csv: missing columns"):
        load_table(bad)
    nan = tmp_path / "nan.csv"
    nan.write_text(",".join(COLS) + "\ntable1,d,0,mse,slam,0,nan\n")
    with pytest.raises(DataError, match="nan.csv: column 'value'"):
        load_records(nan)
    poses = tmp_path / "p.txt"
    poses.write_text("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 2 0 1 0 0 0 0 1 0\n")
    assert load_kitti_poses(poses)[1, 0, 3] == 2.0
    poses.write_text("1 0 0\n")
    with pytest.raises(DataError, match="p.txt: expected N lines of 12 numbers"):
        load_kitti_poses(poses)


def test_figures_draw_from_small_inputs():
    curves = pd.DataFrame({"epoch": [0, 1, 2, 3], "loss_model": [3.0, 2.0, 1.5, 1.2],
                           "loss_slam": [np.nan, np.nan, 0.4, np.nan], "slam_on": [False, False, True, False]})
    assert len(plots.plot_curves({"slam": curves}, ["loss_model", "loss_slam"]).axes) == 2
    line = np.tile(np.eye(4), (5, 1, 1))
    line[:, 0, 3] = np.arange(5.0)
    line[:, 1, 3] = np.arange(5.0) ** 0.5
    fig = plots.plot_trajectories({"ground truth": line, "slam": line + 0.1})
    assert fig.axes[0].get_xlabel() == "x [m]" and fig.axes[0].get_ylabel() == "y [m]"
    grid = np.random.default_rng(0).normal(size=(8, 8))
    assert len(plots.plot_elevation(grid, {"slam": grid + 0.1}).axes) == 6
    assert len(plots.plot_range_images({"dynamic": grid, "static": grid}).axes) == 2
    ablation = pd.DataFrame({"factor": ["gamma"] * 2, "setting": ["0.1", "1.0"], "is_default": [False, True],
                             "seed": [0, 0], "metric": ["mse"] * 2, "value": [0.2, 0.3]})
    assert len(plots.plot_ablation(ablation, "mse").axes) == 1
