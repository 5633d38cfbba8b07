"""A lock file for runs that write the same outputs (two `diffslam prepare` on one `data.root`).

`output_lock(folder)` holds an exclusive `fcntl.flock` on `folder/.diffslam.lock` for the duration of a
`with` block. The lock file records who holds it (pid, host, command, start time); a second run waits for it,
saying who holds it, or with `timeout_s` raises a `DataError` naming the holder. The operating system
releases the lock when its holder exits, killed or not, so a stale lock file never blocks a later run; a run
that finishes removes the file, so it never lingers among the outputs.
Locking is re-entrant within one process (a library call inside a command that already holds the lock).
"""

from __future__ import annotations

import contextlib
import fcntl
import logging
import os
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from diffslam.errors import DataError

LOCK_NAME = ".diffslam.lock"
POLL_S = 0.2
log = logging.getLogger(__name__)
_held: dict[Path, int] = {}
"""Lock files this process holds -> nesting depth."""


def _holder(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError):
        text = ""
    return text or "another process"


def _try_lock(fd: int) -> bool:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


@contextmanager
def output_lock(folder: str | Path, timeout_s: float | None = None) -> Iterator[Path]:
    """Hold the lock of output folder `folder` (created if missing); wait for another holder (forever when
    `timeout_s` is None), else `DataError` naming the lock file and its holder. Yields the lock file's path."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise DataError(f"{folder}: not a folder (an output folder is needed here)")
    folder.mkdir(parents=True, exist_ok=True)
    path = (folder / LOCK_NAME).resolve()
    if path in _held:
        _held[path] += 1
        try:
            yield path
        finally:
            _held[path] -= 1
        return
    fd = _acquire(path, timeout_s)
    try:
        with contextlib.suppress(OSError):  # who holds it is for the waiters' message: a full disk may refuse it
            os.pwrite(fd, (f"pid {os.getpid()} on {socket.gethostname()} ({' '.join(sys.argv[:2])}) since "
                           f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n").encode(), 0)
        _held[path] = 1
        try:
            yield path
        finally:
            del _held[path]
            path.unlink(missing_ok=True)  # before the unlock: a waiter then finds its file gone and retries
    finally:
        os.close(fd)  # closing releases the flock


def _acquire(path: Path, timeout_s: float | None) -> int:
    """An open descriptor of `path` holding its flock, the file still the one at `path` (a holder removes it
    on release, so a waiter that locked the removed file tries again)."""
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    said = ""
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        while not _try_lock(fd):
            holder = _holder(path)
            if deadline is not None and time.monotonic() >= deadline:
                os.close(fd)
                raise DataError(f"{path}: locked by {holder}" + ("; wait for it to finish" if not timeout_s else
                                                                 f" (still, after {timeout_s:g} s)"))
            if holder != said:  # once per holder
                log.warning("%s: locked by %s; waiting for it to finish", path, holder)
                print(f"diffslam: waiting: {path} is locked by {holder}", file=sys.stderr, flush=True)
                said = holder
            time.sleep(POLL_S)
        try:
            if os.stat(path).st_ino == os.fstat(fd).st_ino:
                return fd
        except FileNotFoundError:
            pass
        os.close(fd)
