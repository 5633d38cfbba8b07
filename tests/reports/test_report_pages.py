"""What a reader of an exported report sees: every row of every frame (no pandas truncation), each verdict once,
wide frames split to fit the page; and the same inputs give the same bytes (notebook and HTML)."""

import html
import shutil
from pathlib import Path

import pandas as pd
import pytest

import diffslam.experiments.declared  # noqa: F401  (declares the tables)
from diffslam.reports.notebook import table_report
from diffslam.reports.render import parse_parameters, render_report
from diffslam.reports.show import (
    PAGE_PX,
    column_widths,
    fits,
    is_truncated,
    page_parts,
    split_columns,
    table_html,
)
from diffslam.reports.summary import report_summary
from diffslam.results.records import records_path

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = REPO / "notebooks"
OVERVIEW_INPUTS = {"tables_dir": "tables", "records_dir": "metrics/records", "trajectories_dir": "metrics/trajectories",
                   "stats_path": "metrics/dataset.json", "slam_branch_path": "metrics/slam_branch.json"}
TABLES = ["table1_gndnet", "table2_dslr_chamfer", "tableA1_dslr_chamfer_runs", "table3_dslr_slam",
          "table4_ae_chamfer", "tableA2_ae_chamfer_runs"]


def test_a_long_frame_is_shown_whole_and_a_wide_one_split_to_fit_the_page():
    long = pd.DataFrame({"run": [f"run{i}" for i in range(78)], "value": range(78)})
    assert not is_truncated(table_html(long)) and "run77" in table_html(long) and "run40" in table_html(long)
    assert is_truncated(long.to_html(max_rows=10))  # the marker the check looks for is pandas' own
    wide = pd.DataFrame({f"column number {i} of the frame": ["a fairly long cell text, wrapped"] * 40
                         for i in range(20)})
    parts = split_columns(wide)
    assert len(parts) > 1 and [c for p in parts for c in p.columns] == list(wide.columns)
    for part in parts:
        index, widths = column_widths(part)
        assert index + sum(widths) <= PAGE_PX
    assert table_html(wide).count("<table") == len(parts)
    few = pd.DataFrame({f"metric {i} (variant, paper)": [f"{i}.123 ± 0.01 (n=3)"] * 2 for i in range(12)},
                       index=["carla64 run 0", "ard16 run 3"])
    shown, transposed = page_parts(few)
    assert transposed and shown[0].shape == (12, 2) and fits(shown[0])  # a few rows of many columns: one table


@pytest.mark.slow
def test_the_overview_shows_every_row_and_each_verdict_once_and_renders_to_the_same_bytes(tmp_path):
    """On the committed run's results (78 reference rows, which pandas cut to 10): all shown, each verdict once,
    and two renders of the same inputs give the same bytes."""
    parameters = parse_parameters([f"{key}={REPO / value}" for key, value in OVERVIEW_INPUTS.items()])
    executed, page_path = render_report("overview", parameters, NOTEBOOKS, tmp_path / "reports")
    first = (executed.read_bytes(), page_path.read_bytes())
    page = page_path.read_text()
    assert not is_truncated(page), "a frame in the overview is cut by pandas"
    records = sorted((REPO / OVERVIEW_INPUTS["records_dir"]).glob("*.csv"))
    _, verdicts = report_summary(records, trajectories_dir=REPO / OVERVIEW_INPUTS["trajectories_dir"])
    for name, text in verdicts.items():
        times = page.count(html.escape(text, quote=False))
        assert times == 1, f"{name}'s verdict is printed {times} times"
    references = pd.concat([table_report(REPO / "tables" / f"{stem}.csv",
                                         records_path(REPO / "tables" / f"{stem}.csv", REPO / "metrics/records"))
                            .references for stem in TABLES])
    assert len(references) > 60  # more than pandas shows uncut: without show_table the marker is there
    shutil.rmtree(tmp_path / "reports")
    executed, page_path = render_report("overview", parameters, NOTEBOOKS, tmp_path / "reports")
    assert (executed.read_bytes(), page_path.read_bytes()) == first
    assert b"start_time" not in first[0] and b'"id": "injected-parameters"' in first[0]
