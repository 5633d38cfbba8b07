"""Atomic file writes: write to a temporary file in the same folder, then rename it into place.

A killed process therefore leaves either the previous file or the new one, never a half-written file
that a later pipeline stage could take as valid; a full disk leaves the previous file and a one-line error.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import json
import math
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from diffslam.errors import OutputError
from diffslam.inputs import check_output

WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EISDIR, errno.ENOTDIR,
                errno.EFBIG, errno.EIO, errno.EEXIST}
"""The errnos of an output that cannot be written, turned into `OutputError`s naming the output."""


def output_error(path: str | Path, err: OSError) -> OutputError:
    """A one-line `OutputError` naming `path` and why it could not be written."""
    return OutputError(f"{path}: cannot write it ({err.strerror or err}); the previous file, if any, is kept")


def _remove_stale(path: Path) -> None:
    """Remove the temporary files that killed writers of `path` left (their process no longer runs)."""
    for stale in path.parent.glob(f".{glob.escape(path.name)}.*.tmp{glob.escape(path.suffix)}"):
        pid = stale.name[len(path.name) + 2:].split(".", 1)[0]
        if pid.isdigit() and not _running(int(pid)):
            stale.unlink(missing_ok=True)


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def atomic_path(path: str | Path, in_place: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success it replaces `path`, on error it is removed (and the
    previous `path` kept). A full disk, a read-only folder or a folder at `path` is an `OutputError`; a file the
    command has read (`diffslam.inputs`) is a `ParamsError`, unless the command updates it `in_place`."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a folder; give the path of a file to write")
    if not in_place:
        check_output(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{path.suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(path)
        yield tmp
        os.replace(tmp, path)
    except OutputError:
        raise
    except OSError as err:
        if err.errno not in WRITE_ERRORS:
            raise
        raise output_error(path, err) from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def atomic_write(path: str | Path, writer: Callable[[Path], object], in_place: bool = False) -> Path:
    """Call `writer(tmp_path)` and rename the result onto `path` (`in_place`: as `atomic_path`)."""
    with atomic_path(path, in_place) as tmp:
        writer(tmp)
    return Path(path)


def finite_json(obj: object) -> object:
    """`obj` with every NaN or inf float (Python or numpy) replaced by None: JSON has no NaN, and Python's bare
    `NaN` in a metrics file is read as a number by some tools and refused by others (DVC, jq)."""
    if isinstance(obj, dict):
        return {key: finite_json(value) for key, value in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(value) for value in obj]
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def write_json(path: str | Path, obj: object) -> Path:
    """Write `obj` as indented JSON, atomically; a non-finite number is written as null (`finite_json`)."""
    text = json.dumps(finite_json(obj), indent=2, sort_keys=True, allow_nan=False) + "\n"
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
