"""Shared by every test.

Under pytest-xdist (`make test-fast`: `-n auto`), each worker runs numpy's, torch's and MKL's kernels on one
thread (unless the environment already says how many): the workers are the parallelism, and two workers of two
threads each on a 2-core machine spend most of their CPU time spinning in each other's way (the fast loop's
torch-heavy tests took about twice the wall and CPU time). `make test` runs in one process, with the libraries'
defaults.

The `fast` Hypothesis profile (`helpers.properties`) is registered before pytest's Hypothesis plugin loads the
profile that `--hypothesis-profile` names (`make test-fast`: `fast`).
"""

import os

import pytest

if os.environ.get("PYTEST_XDIST_WORKER"):  # set by xdist before a worker reads its conftests; torch not loaded yet
    for _name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(_name, "1")


@pytest.hookimpl(tryfirst=True)  # before the Hypothesis plugin's own pytest_configure, which loads the profile
def pytest_configure(config):
    if config.getoption("--hypothesis-profile", None):
        import helpers.properties  # noqa: F401  (registers the profile)
