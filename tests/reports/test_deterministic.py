"""An executed notebook without its run's times and random ids: what `diffslam report` saves and exports."""

import nbformat

from diffslam.reports.deterministic import INJECTED, normalise


def _executed(injected_id: str) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.metadata["papermill"] = {"start_time": "2026-01-01T10:00", "end_time": "2026-01-01T10:01", "duration": 61.0,
                                "output_path": "reports/.overview.ipynb.tmp-1234", "parameters": {"seed": 0}}
    params = nbformat.v4.new_code_cell("seed = 1", id=injected_id)
    params.metadata.update(tags=[INJECTED], papermill={"start_time": "t0", "duration": 0.1, "status": "completed"})
    kept = nbformat.v4.new_code_cell("x = 1", id="cell-01")
    kept.metadata["execution"] = {"iopub.status.busy": "2026-01-01T10:00:01.123Z"}
    other = nbformat.v4.new_markdown_cell("new", id="a1b2c3d4")
    nb.cells = [kept, params, other]
    return nb


def test_two_runs_normalise_to_the_same_notebook_and_the_source_ids_are_kept():
    a = normalise(_executed("f00dcafe"), {"cell-01"}, "reports/overview.ipynb")
    b = normalise(_executed("deadbeef"), {"cell-01"}, "reports/overview.ipynb")
    assert nbformat.writes(a) == nbformat.writes(b)
    assert [c.id for c in a.cells] == ["cell-01", INJECTED, "generated-02"]
    assert a.metadata.papermill == {"output_path": "reports/overview.ipynb", "parameters": {"seed": 0}}
    assert "execution" not in a.cells[0].metadata and a.cells[1].metadata.papermill == {"status": "completed"}
