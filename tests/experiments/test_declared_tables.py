"""The tables' declarations (`diffslam.results.tables`): a toy experiment's table, declared in-process as its
package would declare it, reaches the paper column, the headline, the README's results block, docs/results.md,
the summary and the reference rule with no edit elsewhere; the built-in declarations match dvc.yaml."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.errors import DataError, ParamsError
from diffslam.experiments import declared
from diffslam.reports.headline import headline_metrics
from diffslam.reports.informative import reference_comparisons, uninformative_reason
from diffslam.reports.readme import results_detail, results_markdown
from diffslam.reports.summary import summary_rows
from diffslam.results import tables
from diffslam.results.records import load_records, load_table, write_results
from diffslam.results.tables import TableSpec, declare, paper_pairs, withdraw

ROOT = Path(__file__).resolve().parents[2]
TOY = TableSpec(name="tableT", stem="tableT_toy_chamfer", title="Table T: Toy model, Chamfer distance",
                primary="chamfer", references=("zero_guess",),
                paper=paper_pairs("synthetic", "0", "chamfer", 1.0, 1.25), headline=True)
COLS = ["table", "dataset", "run", "metric", "variant", "seed", "value"]


@pytest.fixture
def toy():
    """TOY declared for one test, as `diffslam.experiments.declared` declares a package's `TABLES`."""
    declare(TOY)
    yield TOY
    withdraw(TOY.name)


def _records(baseline: list[float], slam: list[float], reference: float) -> pd.DataFrame:
    rows = [("tableT", "synthetic", "0", "chamfer", "baseline", s, v) for s, v in enumerate(baseline)]
    rows += [("tableT", "synthetic", "0", "chamfer", "slam", s, v) for s, v in enumerate(slam)]
    rows += [("tableT", "synthetic", "0", "chamfer", "zero_guess", 0, reference)]
    return pd.DataFrame(rows, columns=COLS)


def _write(root: Path, records: pd.DataFrame) -> Path:
    path = root / "tables" / f"{TOY.stem}.csv"
    write_results(records, path, root / "records" / f"{TOY.stem}.csv")
    return path


def test_a_declared_table_reaches_every_reader(toy, tmp_path):
    path = _write(tmp_path, _records([2.0, 2.2, 2.1], [1.6, 1.7, 1.65], 4.0))
    table, records = load_table(path), load_records(tmp_path / "records" / f"{TOY.stem}.csv")
    paper = table.set_index("variant")["paper"]
    assert paper["slam"] == 1.0 and paper["baseline"] == 1.25 and pd.isna(paper["zero_guess"])
    assert set(headline_metrics(table, records)["synthetic"]) == {"baseline", "slam", "zero_guess", "diff"}
    compared = reference_comparisons(table)
    assert compared[["reference", "primary", "beats"]].values.tolist() == [["zero_guess", True, True]]
    assert uninformative_reason(table, records) is None
    block = results_markdown(tmp_path / "tables", tmp_path / "records", tmp_path / "traj", tmp_path / "none.json")
    line = next(x for x in block.splitlines() if x.startswith("- **Table T: Toy model**: "))
    assert "SLAM loss lowers Chamfer distance" in line and "synthetic" in line
    assert block.index("- **Table 1: GndNet") < block.index("- **Table T")  # declared after the built-in ones
    detail = results_detail(tmp_path / "tables", tmp_path / "records", tmp_path / "traj", tmp_path / "none.json")
    assert f"## {TOY.title}" in detail and "zero_guess in 1 of 1 cell(s)" in detail
    assert summary_rows(records, primary_only=True)["table"].tolist() == ["tableT"]
    out = tmp_path / "headline.json"
    result = CliRunner().invoke(app, ["headline", "--table", str(path), "--records",
                                      str(tmp_path / "records" / f"{TOY.stem}.csv"), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.is_file()


def test_the_declared_references_decide_whether_the_table_is_informative(toy, tmp_path):
    path = _write(tmp_path, _records([2.0, 2.2, 2.1], [1.6, 1.7, 1.65], 1.5))
    reason = uninformative_reason(load_table(path))
    assert reason is not None and reason.startswith("uninformative: the baseline does not beat zero_guess")


def test_an_undeclared_table_has_no_paper_values_and_no_headline(tmp_path):
    records = _records([2.0, 2.2], [1.6, 1.7], 4.0)
    path = _write(tmp_path, records)
    assert load_table(path)["paper"].isna().all()
    with pytest.raises(DataError, match="expected rows of one table among"):
        headline_metrics(load_table(path), records)


def test_a_lookup_before_any_declaration_names_the_declaring_module(monkeypatch):
    monkeypatch.setattr(tables, "_DECLARED", {})
    with pytest.raises(tables.NoTablesDeclared, match="import diffslam.experiments.declared"):
        tables.primary_metrics()


def test_declaring_a_taken_name_or_stem_is_an_error(toy):
    declare(TOY)  # the same declaration again: a no-op
    with pytest.raises(ParamsError, match="'tableT' is already declared"):
        declare(TableSpec(name="tableT", stem="other", title="Table T", primary="ate"))
    with pytest.raises(ParamsError, match="stem 'tableT_toy_chamfer' is already declared by 'tableT'"):
        declare(TableSpec(name="tableU", stem=TOY.stem, title="Table U", primary="ate"))
    with pytest.raises(ParamsError, match="unknown rule 'vibes'"):
        TableSpec(name="tableV", stem="v", title="Table V", primary="ate", rule="vibes")


def test_the_built_in_declarations_match_the_pipeline():
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    assert stages["headline"]["matrix"]["table"] == [s.stem for s in declared.TABLES if s.headline]
    for spec in declared.TABLES:
        assert spec.primary in {metric for (_, _, metric, _) in spec.paper}, spec.name
        assert any(f"tables/{spec.stem}.csv" in stage.get("cmd", "") for stage in stages.values()), spec.stem
    modules = {f"src/diffslam/experiments/{name}/tables.py" for name in declared.tables_modules()}
    modules |= {"src/diffslam/experiments/catalogue.py", "src/diffslam/experiments/declared.py"}
    readers = {name: set(stage["deps"]) for name, stage in stages.items()
               if "src/diffslam/experiments/declared.py" in stage.get("deps", [])}
    assert {"headline", "report_table1", "report_overview"} <= set(readers)  # notebooks read the declarations too
    assert all(modules <= deps for deps in readers.values()), {n: modules - d for n, d in readers.items()}
