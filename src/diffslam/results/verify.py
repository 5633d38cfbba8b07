"""Did this run reproduce the committed results? Each results file of the workspace against its committed bytes.

The committed run is the reference: after `dvc repro` a user runs `diffslam verify` (or `make verify`) and reads,
per results file, whether the run made the same bytes, and for each that differs the first differing line (the
row of a table, the entry of `dvc.lock`, whose hashes of the DVC-cached outputs, trained models included, stand
for those files). The results files are every file git tracks under `RESULTS` (and `dvc.lock`); the timing files
(`TIMINGS`, each epoch's wall time) are the one output that differs between runs, so they are counted, not
compared. A file git does not track under those folders is named too: an output the commit lacks.

The workspace's bytes are hashed the way git hashes a blob, so that only a differing file's committed text is
read back from git.
"""

from __future__ import annotations

import hashlib
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from diffslam.errors import DataError

RESULTS = ("dvc.lock", "tables", "metrics", "reports")
"""The results: the lock file (the hashes of the cached outputs) and the folders of tables, metrics and reports."""
TIMINGS = ("metrics/timings",)
"""Wall times of the training epochs: expected to differ between runs, so not compared."""
SHOWN = 120
"""Characters of a differing line that the report shows."""


@dataclass
class Verification:
    """The outcome: files that reproduced, differ (path -> where), are missing or new, and the timing files."""

    reproduced: list[str] = field(default_factory=list)
    differ: dict[str, str] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)
    new: list[str] = field(default_factory=list)
    timings: int = 0
    timings_changed: int = 0

    @property
    def ok(self) -> bool:
        return not (self.differ or self.missing or self.new)


def _git(root: Path, *args: str) -> bytes:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, check=False)
    except FileNotFoundError:
        raise DataError("diffslam verify needs git on PATH (it compares the workspace with a commit)") from None
    if done.returncode != 0:
        message = (done.stderr.decode(errors="replace").strip().splitlines() or ["git failed"])[0]
        raise DataError(f"{root}: git {' '.join(args[:2])}: {message}")
    return done.stdout


def blob_id(data: bytes) -> str:
    """git's object id of a blob holding `data` (what `git hash-object` prints)."""
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def _is_timing(path: str) -> bool:
    return any(path == t or path.startswith(t + "/") for t in TIMINGS)


def _lock_context(lines: list[str], index: int) -> str:
    """For a line of dvc.lock: the stage and the output or dependency path above it (`stage train_gndnet@0,
    models/gndnet/slam/seed0`)."""
    stage = path = ""
    for line in reversed(lines[:index + 1]):
        stripped = line.strip()
        if not path and stripped.startswith(("- path:", "path:")):
            path = stripped.split("path:", 1)[1].strip()
        if line.startswith("  ") and not line.startswith("   ") and stripped.endswith(":"):
            stage = stripped[:-1]
            break
    return ", ".join(part for part in (f"stage {stage}" if stage else "", path) if part)


def first_difference(path: str, committed: bytes, ours: bytes) -> str:
    """Where `ours` first differs from `committed`: the line (for a CSV also its data row) with both texts, or
    for a binary file the byte offset."""
    try:
        if b"\0" in committed or b"\0" in ours:  # a binary file (npz, png, pt)
            raise UnicodeDecodeError("utf-8", b"", 0, 1, "NUL byte")
        old, new = committed.decode("utf-8").splitlines(), ours.decode("utf-8").splitlines()
    except UnicodeDecodeError:
        offset = next((i for i, (a, b) in enumerate(zip(committed, ours, strict=False)) if a != b),
                      min(len(committed), len(ours)))
        return f"byte {offset} ({len(committed)} bytes committed, {len(ours)} in this run)"
    index = next((i for i, (a, b) in enumerate(zip(old, new, strict=False)) if a != b), min(len(old), len(new)))
    where = f"line {index + 1}"
    if path.endswith(".csv") and index > 0:
        where += f" (row {index})"
    if Path(path).name == "dvc.lock":
        context = _lock_context(new if index < len(new) else old, min(index, max(len(new), len(old)) - 1))
        where += f" ({context})" if context else ""
    committed_line = old[index][:SHOWN] if index < len(old) else "<end of file>"
    our_line = new[index][:SHOWN] if index < len(new) else "<end of file>"
    return f"{where}: committed {committed_line!r}, this run {our_line!r}"


def verify(root: str | Path = ".", rev: str = "HEAD") -> Verification:
    """Compare the results files of the workspace at `root` (a git checkout) with those of commit `rev`."""
    top = Path(_git(Path(root), "rev-parse", "--show-toplevel").decode().strip())
    _git(top, "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}")
    listing = _git(top, "ls-tree", "-r", "-z", "--full-tree", rev, "--", *RESULTS).split(b"\0")
    result = Verification()
    for entry in filter(None, listing):
        meta, name = entry.decode("utf-8", errors="surrogateescape").split("\t", 1)
        _mode, kind, oid = meta.split()
        if kind != "blob":
            continue
        file = top / name
        if _is_timing(name):
            result.timings += 1
            result.timings_changed += not file.is_file() or blob_id(file.read_bytes()) != oid
            continue
        if not file.is_file():
            result.missing.append(name)
            continue
        ours = file.read_bytes()
        if blob_id(ours) == oid:
            result.reproduced.append(name)
        else:
            result.differ[name] = first_difference(name, _git(top, "cat-file", "blob", oid), ours)
    untracked = _git(top, "ls-files", "-z", "--others", "--exclude-standard", "--", *RESULTS).split(b"\0")
    for raw in filter(None, untracked):
        name = raw.decode("utf-8", errors="surrogateescape")
        if _is_timing(name):
            result.timings += 1
            result.timings_changed += 1
        else:
            result.new.append(name)
    return result


def report_lines(result: Verification, rev: str = "HEAD", list_reproduced: bool = False) -> list[str]:
    """The report of `verify`: one line per file that did not reproduce, and a count of those that did."""
    total = len(result.reproduced) + len(result.differ) + len(result.missing)
    lines = [f"reproduced: {name}" for name in result.reproduced] if list_reproduced else []
    lines += [f"DIFFERS: {name}: {where}" for name, where in sorted(result.differ.items())]
    lines += [f"MISSING: {name} (committed at {rev}, not in the workspace)" for name in sorted(result.missing)]
    lines += [f"NEW: {name} (in the workspace, not committed at {rev})" for name in sorted(result.new)]
    lines.append(f"timing files (wall times, not compared): {result.timings}, {result.timings_changed} changed")
    if result.ok:
        lines.append(f"all reproduced: {total} of {total} committed results files bit for bit ({rev})")
    else:
        lines.append(f"NOT all reproduced: {len(result.reproduced)} of {total} committed results files bit for "
                     f"bit ({rev}); {len(result.differ)} differ, {len(result.missing)} missing, {len(result.new)} new")
    return lines
