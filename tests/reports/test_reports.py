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
from diffslam.reports.paired import BELOW_PRACTICAL, PRACTICAL_FRACTION, minimum_detectable_difference
from diffslam.results.records import write_results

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
    assert "not detectable by this design" in verdict(differences(0.05), "table1")
    middle = differences(0.005)
    assert middle.iloc[0]["detectable_absolute"] and not middle.iloc[0]["detectable"]
    assert "not detectable by this design" in verdict(middle, "table1")
    narrow = verdict(differences(0.0005), "table1")
    assert "is -0.00632 at our scale, detectable" in narrow
    assert "3 pairs; MDE 0.00" in narrow and "the paper's -5.3 % is" in narrow
    # it holds here (-0.02 against the paper's -0.0063 at our scale), and the verdict says how large it is
    assert narrow.startswith("MSE on semantickitti: holds: 317 % of the paper's effect (slam - baseline -0.02")
    assert "% of the paper's effect" not in verdict(differences(0.05), "table1")  # not established: no size


def test_an_effect_below_practical_size_is_not_established():
    """Table 4's situation: an interval that excludes zero for 0.5 % of the paper's relative improvement reads
    "not established (effect below practical size)", with its size; at 10 % of it, the claim holds."""
    def rows(shift):
        out = [("table4", "carla64", "avg_9_14", "chamfer", "baseline", s, 9.0) for s in range(3)]
        return _records(out + [("table4", "carla64", "avg_9_14", "chamfer", "slam", s, 9.0 - shift - d)
                               for s, d in enumerate((-0.0001, 0.0, 0.0001))])

    tiny = paired_differences(rows(0.003)).iloc[0]
    assert tiny["ci_high"] < 0 and tiny["outcome"] == BELOW_PRACTICAL
    share = 100 * tiny["mean_diff"] / tiny["paper_at_our_scale"]
    assert 0.1 < share < 1.0 and math.isclose(tiny["effect_share"], share / 100)
    assert verdict(paired_differences(rows(0.003)), "table4").startswith(
        f"Chamfer distance on carla64: not established (effect below practical size): {share:.3g} % of the paper's")
    practical = -PRACTICAL_FRACTION * tiny["paper_at_our_scale"] * 1.01  # just above a tenth of the paper's
    assert paired_differences(rows(practical)).iloc[0]["outcome"] == "holds"
    worse = paired_differences(rows(-0.003)).iloc[0]  # a tiny worsening is not a contradiction either
    assert worse["ci_low"] > 0 and worse["outcome"] == BELOW_PRACTICAL and worse["effect_share"] < 0


def test_unpaired_records_are_left_out():
    rows = [("table3", "carla64", "0", "ate", "slam", 0, 1.0), ("table3", "carla64", "0", "ate", "baseline", 1, 2.0),
            ("table3", "carla64", "0", "ate", "dynamic_input", 0, 9.0)]
    assert paired_differences(_records(rows)).empty


@pytest.mark.parametrize(("low", "high", "lower", "share", "expected"), [
    (-2.0, -1.0, True, math.nan, "holds"), (1.0, 2.0, True, math.nan, "contradicted"),
    (-1.0, 1.0, True, math.nan, "not established"), (1.0, 2.0, False, math.nan, "holds"),
    (-2.0, -1.0, False, math.nan, "contradicted"), (math.nan, math.nan, True, math.nan, "untestable"),
    (-2.0, -1.0, None, math.nan, "untestable"), (-2.0, -1.0, True, 0.5, "holds"),
    (-2.0, -1.0, True, 0.05, BELOW_PRACTICAL), (1.0, 2.0, True, -0.05, BELOW_PRACTICAL),
    (1.0, 2.0, True, -0.2, "contradicted"), (-1.0, 1.0, True, 0.01, "not established")])
def test_claim_outcome(low, high, lower, share, expected):
    assert claim_outcome(low, high, lower, share) == expected


def test_verdict_is_computed_from_the_numbers():
    def rows(slam_values):
        out = [("table1", "semantickitti", "test", "miou", "slam", s, v) for s, v in enumerate(slam_values)]
        return out + [("table1", "semantickitti", "test", "miou", "baseline", s, 0.5) for s in range(3)]

    better = verdict(paired_differences(_records(rows([0.6, 0.62, 0.61]))), "table1")
    worse = verdict(paired_differences(_records(rows([0.4, 0.42, 0.41]))), "table1")
    mixed = verdict(paired_differences(_records(rows([0.4, 0.6, 0.5]))), "table1")
    # the paper reports the same mIoU with and without the SLAM loss: the interval alone decides, and says so
    assert better.startswith("mIoU on semantickitti: holds (the paper reports no effect to size it against) (")
    assert better.count(". ") == 0  # one short sentence
    assert worse.startswith("mIoU on semantickitti: contradicted (") and "holds" not in worse
    assert mixed.startswith("mIoU on semantickitti: not established (slam - baseline")
    assert "untestable" in verdict(paired_differences(_records(rows([0.6]))[:2]), "table1")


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
    choices = [{"model": "dslr", "grid": [0.0001, 0.001, 0.01, 1.0, 10.0], "metric": [5.0, 4.0, 3.0, 2.0, 2.5],
                "metric_name": "chamfer", "chosen": 1.0, "extension": 10.0},
               {"model": "ae", "grid": [0.0, 0.1, 1.0], "metric": [1.0, 2.0, 3.0], "metric_name": "chamfer",
                "chosen": 0.0, "extension": None}]
    fig = plots.plot_gamma_curves(choices)
    assert len(fig.axes) == 2 and fig.axes[0].get_xscale() == "log"
    assert [len(line.get_xdata()) for line in fig.axes[0].lines] == [5, 1, 1]  # the curve, chosen, the extension
