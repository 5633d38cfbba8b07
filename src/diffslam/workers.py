"""Independent pieces of one command run side by side, one process each, the CPU pin's threads apiece.

Why: under the CPU pin (`runtime.cpu_isa`) a process runs every library on one thread so that reductions run
in the same order on every machine, and a command that loops over independent pieces (the KISS-ICP sequences
of Table 3, the candidates of a gamma sweep, the ablation runs) then leaves the other cores idle. Each piece
runs in a process of its own, started from the caller's state as it was before the first piece (a fork, or a
spawned interpreter for `OdometryPool`), so a piece's result does not depend on which other pieces ran, in which
order or how many at once. Unpinned, the libraries already spread over every core: the pieces then run one
after the other in the caller.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from typing import TypeVar

from tqdm import tqdm

from diffslam.config.runtime import RuntimeParams
from diffslam.cpu_pin import pinned_threads

T = TypeVar("T")
R = TypeVar("R")

_PIECE: Callable[[int], object] | None = None
"""The piece a forked worker runs (set by `forked_map` just before it forks; a closure need not pickle)."""


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def pinned_workers(runtime: RuntimeParams, pieces: int | None = None, cores: int | None = None) -> int:
    """How many of `pieces` (None: any number of) independent pieces run at once: under the pin, the usable
    cores divided by the pin's threads (`runtime.jobs`, when a number, caps it), at most `pieces`; unpinned (or
    not started by the command line, which sets the pin), 1."""
    threads = pinned_threads()
    if threads is None:
        return 1
    workers = max(1, (usable_cores() if cores is None else cores) // threads)
    if runtime.jobs != "auto":
        workers = min(workers, runtime.jobs)
    return max(1, workers if pieces is None else min(workers, pieces))


def _run_piece(index: int) -> object:
    assert _PIECE is not None
    return _PIECE(index)


def forked_map(fn: Callable[[T], R], items: Sequence[T], workers: int, desc: str | None = None) -> list[R]:
    """[fn(item) for item in items], `workers` at once, each call in a fresh fork of this process (the fork
    is taken as the process stands when the call starts, so every item sees the same state; what a call
    changes in memory does not come back, only its return value, which must pickle). One worker, or one item:
    in this process. An exception in a call is raised here, as the plain loop would. `desc`: a bar over the
    finished calls."""
    global _PIECE
    if workers <= 1 or len(items) <= 1:
        return [fn(item) for item in tqdm(items, desc=desc, disable=desc is None)]
    _PIECE = lambda index: fn(items[index])  # noqa: E731
    try:
        with multiprocessing.get_context("fork").Pool(min(workers, len(items)), maxtasksperchild=1) as pool:
            done = pool.imap(_run_piece, range(len(items)), chunksize=1)
            return list(tqdm(done, total=len(items), desc=desc, disable=desc is None))
    finally:
        _PIECE = None
