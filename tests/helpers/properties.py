"""The property tests' bounds: derandomised, a fixed number of examples, no example database, so that a run gives
the same result every time.

`make test` runs each property test's full number of examples. `make test-fast` loads the `fast` Hypothesis
profile (`--hypothesis-profile=fast`, registered here and loaded by tests/conftest.py's import), under which each
test runs a quarter of its examples (at least 5): the same derandomised search, cut short.
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

FAST_PROFILE = "fast"
FAST_SHARE = 4
"""Under the fast profile a test runs 1/FAST_SHARE of its examples."""
FAST_MINIMUM = 5

settings.register_profile(FAST_PROFILE, max_examples=100 // FAST_SHARE)  # for a test without its own count


def examples(full: int) -> int:
    """`full` under the default profile (`make test`); a quarter of it, at least FAST_MINIMUM, under the fast one."""
    if settings.get_current_profile_name() == FAST_PROFILE:
        return min(full, max(FAST_MINIMUM, full // FAST_SHARE))
    return full


def bounded(full: int) -> settings:
    """The settings of a property test of `full` examples (`examples(full)` under the loaded profile)."""
    return settings(max_examples=examples(full), deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
