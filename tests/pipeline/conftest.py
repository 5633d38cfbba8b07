"""One smoke-scale pipeline for the end-to-end tests: a fresh clone of the committed tree, the smoke profile,
`dvc repro`, run once per session and shared (the pipeline is most of the suite's time).

The clone runs with this checkout's virtual environment (its `src/` first on the path). Tests that only read
its outputs come first (`test_e2e_smoke.py`); the README test then commits them and runs its blocks there.
"""

from __future__ import annotations

import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers.commands import run

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class SmokeRepo:
    """The reproduced clone and the environment its commands need."""

    path: Path
    env: dict


@pytest.fixture(scope="session")
def smoke_repo(tmp_path_factory) -> SmokeRepo:
    if shutil.which("git") is None:
        pytest.skip("needs git")
    repo = tmp_path_factory.mktemp("smoke") / "repo"
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}", "DVC_NO_ANALYTICS": "1",
           "PYTHONPATH": str(repo / "src"), "OMP_NUM_THREADS": "1", "TQDM_DISABLE": "1", "COLUMNS": "160",
           "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}
    run(["git", "clone", "--quiet", str(ROOT), str(repo)], repo.parent, env, 60)
    (repo / ".venv").symlink_to(Path(sys.prefix), target_is_directory=True)  # the README's `.venv/bin/...`
    run([str(bin_dir / "diffslam"), "profile", "apply", "smoke"], repo, env, 60)
    # The committed lock holds the default run's stages (49 entries, ~5,700 lines); DVC re-reads and rewrites
    # the whole lock after every stage (~2 s each at that size), and the smoke profile re-runs every stage
    # anyway, so starting from no lock cuts the smoke run from ~5.5 to ~4 minutes and tests the same stages.
    (repo / "dvc.lock").unlink(missing_ok=True)
    run([str(bin_dir / "dvc"), "repro"], repo, env, 1800)
    return SmokeRepo(repo, env)
