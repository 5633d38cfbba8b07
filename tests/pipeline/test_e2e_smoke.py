"""End to end: a fresh clone with the smoke profile runs `dvc repro`; every table and every report exists and parses.

The clone (`conftest.smoke_repo`, shared with the README test) runs the committed tree with this checkout's
virtual environment. The smoke profile shrinks every stage (one seed, a few frames, 2-3 epochs; its numbers
mean nothing).
"""

import pytest

from diffslam.experiments import declared
from diffslam.reports import load_records, load_table, records_path
from diffslam.reports.load import load_ablations

TABLES = [spec.stem for spec in declared.TABLES]
REFERENCES = {spec.name: spec.references for spec in declared.TABLES}


@pytest.mark.slow
def test_smoke_profile_pipeline(smoke_repo):
    import nbformat  # here, not at the top: importing it builds jsonschema's IRI grammar (seconds)

    repo = smoke_repo.path
    for stem in TABLES:
        table = load_table(repo / "tables" / f"{stem}.csv")
        assert set(table["variant"]) >= {"baseline", "slam"}, stem
        name = str(table["table"].iloc[0])
        refs = table[table["variant"].isin(REFERENCES.get(name, ()))]
        assert set(refs["variant"]) == set(REFERENCES.get(name, ())) and (refs["n_seeds"] == 1).all(), stem
        load_records(records_path(repo / "tables" / f"{stem}.csv", repo / "metrics" / "records"))
    load_ablations(repo / "metrics" / "ablations.csv")
    for name in sorted(p.stem for p in (repo / "notebooks").glob("*.ipynb")):  # every notebook is a report stage
        book = nbformat.read(repo / "reports" / f"{name}.ipynb", as_version=4)
        errors = [o for c in book.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, f"{name}: {errors[0]}"
        assert (repo / "reports" / f"{name}.html").stat().st_size > 0
