"""Independent pieces side by side: how many at once under the pin, and that a forked piece sees the caller's
state as it was before any piece ran, whatever runs beside it."""

from __future__ import annotations

import pytest

from diffslam.config.runtime import RuntimeParams
from diffslam.cpu_pin import THREADS_MARKER
from diffslam.errors import DataError
from diffslam.workers import forked_map, pinned_workers


def test_workers_follow_the_pinned_threads_the_jobs_cap_and_the_pieces(monkeypatch):
    monkeypatch.delenv(THREADS_MARKER, raising=False)
    assert pinned_workers(RuntimeParams(), 10, cores=8) == 1  # unpinned: the libraries take every core
    monkeypatch.setenv(THREADS_MARKER, "1")
    assert pinned_workers(RuntimeParams(), 10, cores=2) == 2
    assert pinned_workers(RuntimeParams(), 1, cores=2) == 1
    assert pinned_workers(RuntimeParams(jobs=1), 10, cores=2) == 1
    monkeypatch.setenv(THREADS_MARKER, "2")
    assert pinned_workers(RuntimeParams(), 10, cores=8) == 4


def test_each_forked_piece_starts_from_the_callers_state_and_changes_nothing_here():
    state = {"calls": 0}

    def piece(x: int) -> tuple[int, int]:
        state["calls"] += 1  # in the fork: every piece sees 0 before, and the caller keeps 0
        return x * x, state["calls"]

    assert forked_map(piece, [1, 2, 3, 4, 5], workers=2) == [(1, 1), (4, 1), (9, 1), (16, 1), (25, 1)]
    assert state["calls"] == 0
    assert forked_map(piece, [3], workers=2) == [(9, 1)]  # one item: in this process
    assert state["calls"] == 1


def test_an_error_in_a_piece_is_raised_in_the_caller():
    def piece(x: int) -> int:
        if x == 2:
            raise DataError("piece 2: bad input")
        return x

    with pytest.raises(DataError, match="piece 2: bad input"):
        forked_map(piece, [1, 2, 3], workers=2)
