"""Fixtures of the report tests: fabricated pipeline outputs (tables, records, curves, poses, figure samples)."""

import pytest
from helpers.report_outputs import write_fake_outputs


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """A folder laid out like a pipeline run's outputs (tables/, metrics/, reports/figures/), three seeds."""
    root = tmp_path_factory.mktemp("outputs")
    write_fake_outputs(root)
    return root
