"""The ablations report applies the tables' rule to its base model: every panel is marked uninformative when the
default setting does not beat the ablated table's references on its primary metric (GndNet: the RANSAC plane's
MSE), and the panels are left as they are when it does."""

from pathlib import Path

import matplotlib
import pandas as pd
import pytest

import diffslam.experiments.declared  # noqa: F401  (declares the tables)
from diffslam.reports import plots
from diffslam.reports.ablation_check import UNINFORMATIVE_MARK, judge_ablations, mark_panels
from diffslam.reports.render import parse_parameters, render_report
from diffslam.reports.show import is_truncated

matplotlib.use("Agg")
REPO = Path(__file__).resolve().parents[2]


def _results(default_mse: float) -> pd.DataFrame:
    rows = []
    for factor, other in (("gamma", "1.0"), ("k", "5")):
        for seed in (0, 1):
            rows += [(factor, "x", "0.01" if factor == "gamma" else "2", True, seed, "mse", default_mse + 0.01 * seed),
                     (factor, "x", other, False, seed, "mse", 0.3)]
            rows += [(factor, "x", "d", True, seed, "miou", 0.5)]
    return pd.DataFrame(rows, columns=["factor", "key", "setting", "is_default", "seed", "metric", "value"])


REFERENCES = pd.DataFrame(
    [("table1", "semantickitti", "test", "mse", "constant_elevation", 0, 0.34),
     ("table1", "semantickitti", "test", "mse", "ransac_plane", 0, 0.23),
     ("table1", "semantickitti", "test", "miou", "ransac_plane", 0, 0.9)],
    columns=["table", "dataset", "run", "metric", "variant", "seed", "value"])


def test_a_default_that_loses_to_the_ransac_plane_makes_every_panel_uninformative():
    judgement = judge_ablations(_results(0.26), REFERENCES)
    assert judgement.reason.startswith("uninformative: the ablations' default setting does not beat ransac_plane")
    mse = judgement.comparisons[judgement.comparisons["metric"] == "mse"].set_index("reference")
    assert mse.loc["ransac_plane", "baseline"] == pytest.approx(0.265)  # both seeds, each counted once
    assert not mse.loc["ransac_plane", "beats"] and mse.loc["constant_elevation", "beats"]
    fig = mark_panels(plots.plot_ablation(_results(0.26), "mse"), judgement)
    assert len(fig.axes) == 2 and all("UNINFORMATIVE" in ax.get_title() for ax in fig.axes)
    assert fig._suptitle.get_text() == UNINFORMATIVE_MARK


def test_a_default_that_beats_the_references_leaves_the_panels_unmarked():
    judgement = judge_ablations(_results(0.2), REFERENCES)
    assert judgement.reason is None  # losing on mIoU, a secondary metric, does not decide
    fig = mark_panels(plots.plot_ablation(_results(0.2), "mse"), judgement)
    assert [ax.get_title() for ax in fig.axes] == ["gamma", "k"]


@pytest.mark.slow
def test_the_ablations_report_on_the_committed_run_gives_the_rules_verdict_once(tmp_path):
    from diffslam.reports.load import load_ablations
    from diffslam.results.records import load_records

    judgement = judge_ablations(load_ablations(REPO / "metrics/ablations.csv"),
                                load_records(REPO / "metrics/references/gndnet.csv"))
    parameters = parse_parameters([f"results_path={REPO / 'metrics/ablations.csv'}",
                                   f"references_path={REPO / 'metrics/references/gndnet.csv'}",
                                   f"gamma_dir={REPO / 'metrics/gamma'}"])
    _, page = render_report("ablations", parameters, REPO / "notebooks", tmp_path)
    text = page.read_text()
    assert not is_truncated(text)
    if judgement.reason is None:
        assert "Uninformative:" not in text and text.count("the panels below can inform") == 1
    else:
        assert text.count("Uninformative:") == 1 and text.count(judgement.reason[len("uninformative: "):]) == 1
