"""A new experiment added by the README's "Adding a model" recipe alone reaches the reports: the smoke clone
(`conftest.smoke_repo`) holds a toy experiment, added by exactly the files the recipe names
(`helpers.toy_experiment`), whose stages ran in the same `dvc repro`; the overview, the headline step and the
README's results block find its table through its declaration.
"""

import json
import sys

import pytest
from helpers.commands import run
from helpers.toy_experiment import CATALOGUE, EDITS, NAME, ROOT, TABLE, recipe_files, toy_files


def test_the_recipe_names_exactly_the_toys_files_at_most_seven_three_of_them_shared():
    named = recipe_files((ROOT / "README.md").read_text())
    assert len(named) == len(set(named)) and set(named) == toy_files()
    shared = [path for path in named if (ROOT / path).exists()]
    assert len(named) <= 7 and sorted(shared) == sorted(EDITS) and len(shared) <= 3, (named, shared)
    package = f"src/diffslam/experiments/{NAME}/"
    outside = {path for path in named if path.startswith("src/") and not path.startswith(package)}
    assert outside == {CATALOGUE}, "the core touched beyond the catalogue's line"


@pytest.mark.slow
def test_the_toy_experiment_reaches_the_overview(smoke_repo, tmp_path):
    import nbformat  # here, not at the top: importing it builds jsonschema's IRI grammar (seconds)

    repo, env = smoke_repo.path, smoke_repo.env
    assert json.loads((repo / "metrics" / "headline" / f"{TABLE}.json").read_text())["synthetic"]["baseline"] > 0
    overview = nbformat.read(repo / "reports" / "overview.ipynb", as_version=4)
    summary = next(cell for cell in overview.cells if "summary" in cell.metadata.get("tags", []))
    shown = "".join("".join(out.get("data", {}).get("text/html", "")) for out in summary.outputs)
    assert ">tableZ<" in shown and "SLAM loss lowers MSE (synthetic)" in shown, shown[-2000:]
    readme = tmp_path / "README.md"
    readme.write_text((repo / "README.md").read_text())
    run([sys.executable, "-m", "diffslam", "readme-results", "--readme", readme, "--detail", tmp_path / "results.md"],
        repo, env, 300)
    assert "- **Table Z: Toy constant predictor**: " in readme.read_text()
    assert "## Table Z: Toy constant predictor (MSE)" in (tmp_path / "results.md").read_text()
