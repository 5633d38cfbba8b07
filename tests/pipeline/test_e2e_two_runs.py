"""Two runs give the same bytes: in the smoke clone, after its `dvc repro`, a short prepare, one short training
stage (both GndNet variants of a seed) and one report run again (`dvc repro --force --single-item`), and every
results file that `diffslam verify` compares (dvc.lock with the models' and the data's hashes, tables, metrics,
reports) is byte for byte what the first run wrote; only the timing files differ.

It runs before the README's blocks, which commit the clone and change its params (`dvc exp run`).
"""

import pytest
from helpers.commands import run as _run

from diffslam.results.verify import RESULTS, first_difference

STAGES = ["prepare", "train_gndnet@0", "report_table1"]
"""The short prepare, one training stage, one report: about a minute at the smoke scale on 2 cores."""


def _results(repo):
    """{path: bytes} of every results file under `RESULTS`, the timing files aside."""
    files = {}
    for root in RESULTS:
        base = repo / root
        for path in ([base] if base.is_file() else sorted(p for p in base.rglob("*") if p.is_file())):
            name = str(path.relative_to(repo))
            if not name.startswith("metrics/timings/"):
                files[name] = path.read_bytes()
    return files


@pytest.mark.slow
def test_a_second_run_of_prepare_training_and_a_report_writes_the_same_bytes(smoke_repo):
    repo, env = smoke_repo.path, smoke_repo.env
    timings = repo / "metrics/timings/gndnet/baseline_seed0.csv"
    first, first_timing = _results(repo), timings.read_bytes()
    _run(["dvc", "repro", "--force", "--single-item", *STAGES], repo, env, 900)
    second = _results(repo)
    assert sorted(second) == sorted(first)
    changed = {name: first_difference(name, first[name], second[name]) for name in first
               if first[name] != second[name]}
    assert changed == {}, f"a second run changed results files: {changed}"
    assert timings.read_bytes() != first_timing  # the epochs were run again: only their wall times differ
