"""The files a command has read, so that none of them is overwritten as one of its outputs.

`odometry scans -o scans/000.bin` turned the first scan into pose text, `headline --table t.csv --out t.csv` the
table into JSON. The readers of input files (`diffslam.data.validate.require_file`, the result CSVs and pose
files, the params file) call `mark_input`; `diffslam.atomic.atomic_path`, which writes every output, calls
`check_output` before it writes: an output that is the same file as an input (after resolving links: compared
by device and inode) is a `ParamsError` naming both, and the input is left as it was. Commands also call
`refuse_inputs` with their arguments up front, so the refusal comes before any work.

Commands that update a file in place by design (`profile apply` on params.yaml, `readme-results` on the README)
write with `in_place=True`. `diffslam.cli.main` forgets the marks of the previous command (`reset`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from diffslam.errors import ParamsError

_read: dict[tuple[int, int], str] = {}


def _identity(path: str | Path) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


def mark_input(path: str | Path) -> None:
    """Record that this command reads `path` (nothing when it does not exist)."""
    identity = _identity(path)
    if identity is not None:
        _read[identity] = str(path)


def reset() -> None:
    """Forget every input read so far (a new command starts)."""
    _read.clear()


def check_output(path: str | Path) -> None:
    """`ParamsError` when `path` is a file this command has read (the recorded name still names that file: a
    deleted input's inode reused by a new file is not a match)."""
    identity = _identity(path)
    name = _read.get(identity) if identity is not None else None
    if name is not None and _identity(name) == identity:
        raise ParamsError(f"{path}: is an input of this command ({name}); give another path for the output")


def refuse_inputs(outputs: dict[str, str | Path], inputs: Iterable[str | Path]) -> None:
    """`ParamsError` naming the option when an output (option -> path) is the same file as one of `inputs`."""
    identities = {}
    for path in inputs:
        identity = _identity(path)
        if identity is not None:
            identities.setdefault(identity, str(path))
    for option, path in outputs.items():
        identity = _identity(path)
        if identity is not None and identity in identities:
            raise ParamsError(f"{option} {path}: is an input of this command ({identities[identity]}); give "
                              "another path for the output")
