"""`make test-fast` runs the property tests on a quarter of their examples, spread over pytest-xdist's workers;
`make test` (what CI runs) runs every test in one process, each property test on its full number of examples."""

import re
from pathlib import Path

from helpers.properties import FAST_PROFILE, examples
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]


def _recipe(target: str) -> str:
    match = re.search(rf"^{re.escape(target)}:.*\n\t(.*)$", (ROOT / "Makefile").read_text(), re.M)
    assert match, f"no `{target}` target in the Makefile"
    return match[1]


def test_only_the_fast_loop_cuts_the_examples_and_runs_in_workers():
    full, fast = _recipe("test"), _recipe("test-fast")
    assert "--hypothesis-profile" not in full and not re.search(r"(^|\s)(-n|--numprocesses)\b", full)
    assert f"--hypothesis-profile={FAST_PROFILE}" in fast and "-n auto" in fast and '-m "not slow"' in fast


def test_a_property_test_runs_its_full_count_but_under_the_fast_profile():
    loaded = settings.get_current_profile_name()
    try:
        settings.load_profile("default")
        assert [examples(n) for n in (300, 60, 40, 20)] == [300, 60, 40, 20]
        settings.load_profile(FAST_PROFILE)
        assert [examples(n) for n in (300, 60, 40, 20, 8, 3)] == [75, 15, 10, 5, 5, 3]
    finally:
        settings.load_profile(loaded)
