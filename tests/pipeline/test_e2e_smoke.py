"""End to end: a fresh clone with the smoke profile runs `dvc repro`; every table and every report exists and parses.

The clone runs the committed tree with this checkout's virtual environment (its `src/` first on the path).
The smoke profile shrinks every stage (one seed, a few frames, 1-2 epochs; its numbers mean nothing); the
pipeline's ~30 stages then cost about 5 CPU-minutes, mostly process start-up, so the generous timeout
allows for a loaded machine.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from diffslam.reports import load_records, load_table, records_path
from diffslam.reports.informative import REFERENCES
from diffslam.reports.load import load_ablations

ROOT = Path(__file__).resolve().parents[2]
TABLES = ["table1_gndnet", "table2_dslr_chamfer", "tableA1_dslr_chamfer_runs", "table3_dslr_slam",
          "table4_ae_chamfer", "tableA2_ae_chamfer_runs"]


def _run(args: list[str], cwd: Path, env: dict, timeout: float) -> subprocess.CompletedProcess:
    result = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, f"{' '.join(args)} failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}"
    return result


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_smoke_profile_pipeline(tmp_path):
    repo = tmp_path / "repo"
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}", "DVC_NO_ANALYTICS": "1",
           "PYTHONPATH": str(repo / "src"), "OMP_NUM_THREADS": "1", "TQDM_DISABLE": "1"}
    _run(["git", "clone", "--quiet", str(ROOT), str(repo)], tmp_path, env, 60)
    _run([str(bin_dir / "diffslam"), "profile", "apply", "smoke"], repo, env, 60)
    _run([str(bin_dir / "dvc"), "repro"], repo, env, 1200)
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
