"""One smoke-scale pipeline for the end-to-end tests: a fresh clone of the committed tree, a toy experiment added
by the README's "Adding a model" recipe (`helpers.toy_experiment`), the smoke profile, `dvc repro`, run once per
session and shared (the pipeline is most of the suite's time).

The clone runs with this checkout's virtual environment (its `src/` first on the path). It is built in a
background thread from the end of collection, whenever a selected test uses `smoke_repo`: DVC runs one stage
at a time, mostly on one core, so the rest of the suite runs on the other core meanwhile, and the tests that
use the clone are moved to the end of the run (in their own order). Tests that only read its outputs come
first (`test_e2e_smoke.py`, `test_e2e_toy_experiment.py`); the README test then commits them and runs its blocks
there. The toy's files come from this checkout (`tests/pipeline/toy_experiment/`, by this checkout's README), its
stages run in the same `dvc repro` (seconds). The build's own time is printed in the terminal summary (a test's
setup time shows only the wait that was left).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers.toy_experiment import add_toy

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = "smoke_repo"
_BUILD = pytest.StashKey["SmokeBuild"]()


@dataclass
class SmokeRepo:
    """The reproduced clone and the environment its commands need."""

    path: Path
    env: dict


class SmokeBuild:
    """Clone, add the toy experiment, apply the smoke profile, `dvc repro`, one after another in a background thread.

    `wait()` gives the `SmokeRepo` once the build is done, or raises the failing command's error (its output
    tail) in the test that waits; `cancel()` kills the command in flight (its whole process group) and removes
    the clone, for a session that ends before the build does."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="diffslam-smoke-"))
        self.repo = self.root / "repo"
        bin_dir = Path(sys.executable).parent
        self.env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
                    "DVC_NO_ANALYTICS": "1", "PYTHONPATH": str(self.repo / "src"), "OMP_NUM_THREADS": "1",
                    "TQDM_DISABLE": "1", "COLUMNS": "160", "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t",
                    "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}
        self.seconds: float | None = None
        self._bin = bin_dir
        self._error: BaseException | None = None
        self._proc: subprocess.Popen | None = None
        self._cancelled = False
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._build, name="smoke-build", daemon=True)
        self._thread.start()

    def _run(self, args: list, cwd: Path, timeout: float) -> None:
        """One command; an assertion error with its output tail when it fails or runs past `timeout` s."""
        with self._lock:
            if self._cancelled:
                raise RuntimeError("smoke build cancelled")
            self._proc = subprocess.Popen(args, cwd=cwd, env=self.env, stdout=subprocess.PIPE,
                                          stderr=subprocess.PIPE, text=True, start_new_session=True)
        proc, command = self._proc, " ".join(map(str, args))
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self._kill(proc)
            out, err = proc.communicate()
            raise AssertionError(f"{command} ran past {timeout} s:\n{out[-4000:]}\n{err[-4000:]}") from None
        assert proc.returncode == 0, f"{command} failed:\n{out[-4000:]}\n{err[-4000:]}"

    @staticmethod
    def _kill(proc: subprocess.Popen) -> None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the command's own session: DVC's stage processes too
        except ProcessLookupError:
            pass

    def _build(self) -> None:
        start = time.monotonic()
        try:
            self._run(["git", "clone", "--quiet", str(ROOT), str(self.repo)], self.root, 60)
            (self.repo / ".venv").symlink_to(Path(sys.prefix), target_is_directory=True)  # the README's `.venv/bin/`
            add_toy(self.repo)
            self._run([str(self._bin / "diffslam"), "profile", "apply", "smoke"], self.repo, 60)
            # The committed lock holds the default run's stages (~5,700 lines); DVC re-reads and rewrites the
            # whole lock after every stage (~2 s each at that size), and the smoke profile re-runs every stage
            # anyway, so starting from no lock cuts the smoke run by about a quarter and tests the same stages.
            (self.repo / "dvc.lock").unlink(missing_ok=True)
            self._run([str(self._bin / "dvc"), "repro"], self.repo, 1800)
            self.seconds = time.monotonic() - start
        except BaseException as err:  # handed to the test that waits
            self._error = err

    def wait(self) -> SmokeRepo:
        self._thread.join()
        if self._error is not None:
            raise self._error
        return SmokeRepo(self.repo, self.env)

    def cancel(self) -> None:
        with self._lock:
            self._cancelled = True
            if self._proc is not None and self._proc.poll() is None:
                self._kill(self._proc)
        self._thread.join(timeout=60)
        shutil.rmtree(self.root, ignore_errors=True)


@pytest.hookimpl(trylast=True)  # after `-m`/`-k` deselection: build only for a test that will run
def pytest_collection_modifyitems(session, config, items):
    uses = [item for item in items if FIXTURE in getattr(item, "fixturenames", ())]
    if not uses or config.option.collectonly or shutil.which("git") is None:
        return
    items[:] = [item for item in items if FIXTURE not in getattr(item, "fixturenames", ())] + uses
    config.stash[_BUILD] = SmokeBuild()


def pytest_terminal_summary(terminalreporter, config):
    build = config.stash.get(_BUILD, None)
    if build is not None and build.seconds is not None:
        terminalreporter.write_line(f"smoke pipeline (clone, smoke profile, dvc repro): {build.seconds:.1f}s, "
                                    "built in the background from the end of collection")


def pytest_unconfigure(config):
    build = config.stash.get(_BUILD, None)
    if build is not None:
        build.cancel()


@pytest.fixture(scope="session")
def smoke_repo(request) -> SmokeRepo:
    build = request.config.stash.get(_BUILD, None)
    if build is None:
        pytest.skip("needs git")
    return build.wait()
