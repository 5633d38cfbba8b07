"""Report notebooks on fabricated pipeline outputs: the helpers they call, and one notebook executed by papermill."""

from pathlib import Path

import pytest

from diffslam.errors import ParamsError
from diffslam.reports.notebook import find_curves, find_trajectories, loss_terms, slam_flag, table_report
from diffslam.reports.render import parse_parameters, render_report

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


def test_helpers_find_curves_and_trajectories(outputs):
    curves = find_curves(outputs / "metrics/curves/gndnet")
    assert set(curves) == {"baseline/seed0", "slam/seed0"}
    assert slam_flag(curves["slam/seed0"]) == "slam" and loss_terms(curves) == ["loss_model", "loss_slam"]
    groups = find_trajectories(outputs / "metrics/trajectories")
    assert list(groups["carla64/0"])[0] == "ground_truth" and len(groups["carla64/0"]) == 7
    kiss = groups["carla64/0/kiss_icp"]  # the second odometry's folder borrows its run's ground truth
    assert list(kiss)[0] == "ground_truth" and len(kiss) == 7


def test_table_report_keeps_its_own_table(outputs):
    report = table_report(outputs / "tables/tableA1_dslr_chamfer_runs.csv",
                          outputs / "metrics/records/tableA1_dslr_chamfer_runs.csv")
    assert set(report.differences["table"]) == {"tableA1"}
    assert report.verdict.startswith("Chamfer distance on ")
    assert report.layout.index.names == ["dataset", "run"]


def test_every_notebook_has_a_parameters_cell():
    import nbformat

    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        cells = nbformat.read(path, as_version=4).cells
        assert any("parameters" in c.metadata.get("tags", []) for c in cells), path.name


@pytest.mark.slow
def test_overview_notebook_executes_through_the_report_runner(outputs):
    parameters = parse_parameters([f"tables_dir={outputs / 'tables'}", f"records_dir={outputs / 'metrics/records'}",
                                   f"trajectories_dir={outputs / 'metrics/trajectories'}"])
    executed, html = render_report("overview", parameters, NOTEBOOKS, outputs / "reports")
    text = executed.read_text()
    assert "**table3.** ATE on " in text and "image/png" in text
    assert "Targets, measured" in text and "constant_elevation MSE" in text and "pooled_code" in text
    assert "length_ratio" in text  # Table 3's navigation check, per run and seed
    assert html.stat().st_size > 0 and "<html" in html.read_text()[:2000].lower()
    page = html.read_text()
    # the HTML opens with the coloured summary, and hides the code the executed notebook keeps
    assert "<h3>Summary</h3>" in page and "background:#" in page
    assert "show_summary(" in text and "show_summary(" not in page and "import matplotlib" not in page
    assert page.index("<h3>Summary</h3>") < page.index("table3.")


RESULT_NOTEBOOKS = ["overview", "table1_gndnet", "table2_dslr", "table3_navigation", "table4_ae"]


@pytest.mark.parametrize("name", RESULT_NOTEBOOKS)
def test_every_results_notebook_opens_with_its_summary(name):
    """The summary cell follows the parameters cell and passes every records path the notebook reads."""
    import nbformat

    cells = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4).cells
    i = next(k for k, c in enumerate(cells) if "parameters" in c.metadata.get("tags", []))
    summary = cells[i + 1]
    assert summary.metadata.get("tags") == ["summary"] and "show_summary(" in summary.source
    for line in cells[i].source.splitlines():
        if line.startswith("records"):
            assert line.split("=")[0].strip() in summary.source, f"{name}: the summary leaves out {line}"


def test_report_parameters_are_typed_like_papermills_and_bad_ones_named():
    assert parse_parameters(["seed=0", "gamma=0.5", "path=tables/t.csv", "flag=True"]) == {
        "seed": 0, "gamma": 0.5, "path": "tables/t.csv", "flag": True}
    with pytest.raises(ParamsError, match="'seed'"):
        parse_parameters(["seed"])
    with pytest.raises(ParamsError, match="no such report notebook"):
        render_report("absent", {}, NOTEBOOKS)


def test_readme_results_block_is_filled_from_the_tables(outputs, tmp_path):
    from diffslam.reports.readme import update_readme

    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- results:start -->\nSTALE-TEXT\n<!-- results:end -->\nkept\n")
    update_readme(readme, outputs / "tables", outputs / "metrics/records", outputs / "metrics/trajectories",
                  tmp_path / "docs" / "results.md")
    text = readme.read_text()
    assert "STALE-TEXT" not in text and text.endswith("kept\n")
    block = text.split("<!-- results:start -->\n")[1].split("<!-- results:end -->")[0].splitlines()
    # a guide's block: one line per table with its verdict, the numbers in full in the detail file it links
    assert len(block) <= 30 and max(len(line) for line in block) <= 200, block
    assert sum(line.startswith("- **Table") for line in block) == 6 and "*Verdict:*" not in text
    assert any(line.startswith("- **Table 1: GndNet**: SLAM loss lowers MSE: semantickitti ") for line in block)
    assert block[-1].endswith("[docs/results.md](docs/results.md).")
    detail = (tmp_path / "docs" / "results.md").read_text()
    assert detail.count("*Verdict:*") == 6 and "| carla64 | avg_9_14 | chamfer |" in detail
