"""Faults around the outputs: concurrent runs on one output folder, a full disk at the writer, a killed or failing
report. Each leaves the previous outputs whole and says so in one line; none leaves a partial file behind."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_hostile_input import cli, refused

from diffslam.errors import DataError

SET = {"splits": {"train": ["a", "b"]}, "frames": {"train": 2},
       "sensor": {"beams": 8, "width": 64, "fov_up_deg": 2.0, "fov_down_deg": -24.8}}


def _params(tmp_path: Path, root: Path) -> Path:
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump({"data": {"root": str(root), "ard16": SET}}))
    return path


def _prepare_args(params: Path, tmp_path: Path) -> list:
    return ["prepare", "-p", params, "--set", "ard16", "--stats-out", tmp_path / "stats.json"]


def _set_files(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((root / "ard16").iterdir())}


@pytest.fixture(scope="module")
def prepared(tmp_path_factory) -> tuple[Path, Path]:
    """(params file, data root) of a prepared two-sequence set."""
    tmp = tmp_path_factory.mktemp("prepared")
    params = _params(tmp, tmp / "bench")
    code, _, err = cli(*_prepare_args(params, tmp))
    assert code == 0, err
    return params, tmp / "bench"


def _wait_for(predicate, timeout: float = 60.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def _diffslam(*args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", "from diffslam.cli import main; main()", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


@pytest.mark.slow  # two prepare processes at once
def test_concurrent_prepares_take_turns_and_keep_the_set_whole(prepared, tmp_path):
    """Two prepares of one root, started while the root is locked and released together: one builds while the
    other waits, saying who holds the root; the set is whole afterwards, no build folder or lock file left."""
    from diffslam.filelock import output_lock

    params, root = prepared
    before = _set_files(root)
    logs = [tmp_path / "first.err", tmp_path / "second.err"]
    with output_lock(root):
        runs = [subprocess.Popen([sys.executable, "-c", "from diffslam.cli import main; main()",
                                  *map(str, _prepare_args(params, tmp_path))], stdout=subprocess.DEVNULL,
                                 stderr=log.open("w")) for log in logs]
        _wait_for(lambda: all("is locked by pid" in log.read_text() for log in logs), what="both to wait")
    for run in runs:
        run.wait(timeout=120)
    errs = [log.read_text() for log in logs]
    assert [run.returncode for run in runs] == [0, 0], errs
    assert all(f"locked by pid {os.getpid()} " in err for err in errs)
    # the second to get the lock waited for the first, and said so
    assert sum(any(f"locked by pid {run.pid} " in err for run in runs) for err in errs) == 1, errs
    assert _set_files(root) == before  # same seed, same set; never half-built
    assert sorted(p.name for p in root.iterdir()) == ["ard16"]  # no lock file, no build folder left


def test_a_held_lock_names_its_holder(tmp_path):
    from diffslam.filelock import LOCK_NAME, output_lock

    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom diffslam.filelock import output_lock\n"
                               f"with output_lock({str(tmp_path)!r}):\n    print('held', flush=True)\n"
                               "    time.sleep(60)"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(DataError, match=f"locked by pid {holder.pid} on "), output_lock(tmp_path, timeout_s=0):
            pass
    finally:
        holder.kill()
        holder.wait()
    with output_lock(tmp_path, timeout_s=0):  # released by the kill, whatever the file says
        assert (tmp_path / LOCK_NAME).read_text().startswith(f"pid {os.getpid()} ")


def _full_disk(monkeypatch, match: str) -> None:
    """Every write through `Path.write_text` / numpy's `savez` to a path containing `match` fails as on a full disk."""
    import numpy as np

    def fail(path) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    write_text, savez = Path.write_text, np.savez
    monkeypatch.setattr(Path, "write_text", lambda self, *a, **k: fail(self) if match in str(self)
                        else write_text(self, *a, **k))
    monkeypatch.setattr(np, "savez", lambda file, *a, **k: fail(getattr(file, "name", file)) if match in
                        str(getattr(file, "name", file)) else savez(file, *a, **k))


def test_a_full_disk_during_prepare_keeps_the_previous_set(prepared, tmp_path, monkeypatch):
    params, root = prepared
    before = _set_files(root)
    _full_disk(monkeypatch, ".npz")
    line = refused(*_prepare_args(params, tmp_path))
    assert "No space left on device" in line and ".npz" in line
    assert _set_files(root) == before and sorted(p.name for p in root.iterdir()) == ["ard16"]


@pytest.mark.parametrize(("key", "where"), [("path", "ard16"), ("path", "ard16/sub"), ("path", ".ard16.old"),
                                           ("path", "kitti/x"), ("split_paths", "ard16")])
def test_source_data_inside_a_folder_prepare_replaces_is_refused_before_anything_is_touched(tmp_path, key, where):
    """`data.ard16.path: bench/ard16` exited 0 and deleted the source .npy files and the user's notes."""
    root = tmp_path / "bench"
    source = root / where
    source.mkdir(parents=True)
    np.save(source / "s0.npy", np.zeros((2, 3, 4), np.float32))
    (source / "notes.txt").write_text("mine\n")
    real = {"source": "dslr", "splits": {"test": ["0"]}, "frames": {"test": 0}}
    real |= {"path": str(source)} if key == "path" else {"split_paths": {"test": str(source)}}
    params = tmp_path / "p.yaml"
    params.write_text(yaml.safe_dump({"data": {"root": str(root), "ard16": real}}))
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    line = refused(*_prepare_args(params, tmp_path))
    shown = "split_paths.test" if key == "split_paths" else "path"
    assert f"data.ard16.{shown}: {source} lies in " in line and "a folder that prepare replaces" in line
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == before
    assert (source / "notes.txt").read_text() == "mine\n"


def test_a_set_folder_that_is_a_link_is_written_through(tmp_path):
    """The first run replaced the link by a folder; later runs failed and left a build folder behind."""
    root, disk = tmp_path / "bench", tmp_path / "bigdisk"
    (disk / "ard16").mkdir(parents=True)
    (disk / "ard16" / "old.txt").write_text("the previous set\n")
    root.mkdir()
    (root / "ard16").symlink_to(disk / "ard16")
    params = _params(tmp_path, root)
    for _ in range(2):
        code, _, err = cli(*_prepare_args(params, tmp_path))
        assert code == 0, err
        assert (root / "ard16").is_symlink() and (disk / "ard16" / "meta.json").is_file()
        assert not (disk / "ard16" / "old.txt").exists()
        assert sorted(p.name for p in root.iterdir()) == ["ard16"]
        assert sorted(p.name for p in disk.iterdir()) == ["ard16"]


def test_prepared_folders_follow_the_umask(tmp_path):
    """mkdtemp's build folder is drwx------: a group sharing the benchmark could not read it."""
    previous = os.umask(0o022)
    try:
        code, _, err = cli(*_prepare_args(_params(tmp_path, tmp_path / "bench"), tmp_path))
    finally:
        os.umask(previous)
    assert code == 0, err
    assert (tmp_path / "bench" / "ard16").stat().st_mode & 0o777 == 0o755


def test_a_full_disk_during_headline_keeps_the_previous_file(tmp_path, monkeypatch):
    from helpers.report_outputs import write_fake_outputs

    write_fake_outputs(tmp_path)
    args = ("headline", "--table", tmp_path / "tables/table1_gndnet.csv", "--records",
            tmp_path / "metrics/records/table1_gndnet.csv", "--out", tmp_path / "h.json")
    assert cli(*args)[0] == 0
    before = (tmp_path / "h.json").read_text()
    _full_disk(monkeypatch, "h.json")
    assert f"{tmp_path / 'h.json'}: cannot write it (No space left on device)" in refused(*args)
    assert (tmp_path / "h.json").read_text() == before and json.loads(before)
    assert sorted(p.name for p in tmp_path.glob("*h.json*")) == ["h.json"]


def test_a_full_disk_during_odometry_keeps_the_previous_poses(tmp_path, monkeypatch):
    import numpy as np
    from test_hostile_input import _room

    scans = tmp_path / "scans"
    scans.mkdir()
    np.save(scans / "a.npy", _room())
    np.save(scans / "b.npy", _room(0.2))
    (tmp_path / "p.txt").write_text("previous\n")
    monkeypatch.setattr(np, "savetxt", lambda path, *a, **k: (_ for _ in ()).throw(
        OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))))
    assert "p.txt: cannot write it (No space left on device)" in refused("odometry", scans, "-o", tmp_path / "p.txt")
    assert (tmp_path / "p.txt").read_text() == "previous\n" and sorted(os.listdir(tmp_path)) == ["p.txt", "scans"]


def test_dataset_stats_on_a_corrupt_sequence_names_the_file(prepared, tmp_path):
    params, root = prepared
    copy = tmp_path / "bench"
    (copy / "ard16").mkdir(parents=True)
    for name, data in _set_files(root).items():
        (copy / "ard16" / name).write_bytes(data[:300] if name == "a.npz" else data)
    params_copy = _params(tmp_path, copy)
    assert f"{copy / 'ard16' / 'a.npz'}: cannot read sequence" in refused("dataset-stats", "-p", params_copy,
                                                                          "--set", "ard16")


# --- reports ----------------------------------------------------------------------------------------------------

def _notebook(folder: Path, name: str, body: str) -> None:
    """A report notebook: a parameters cell (`path`, `pause_s`) and `body`."""
    import nbformat  # here, not at the top: importing it builds jsonschema's IRI grammar (seconds)

    folder.mkdir(parents=True, exist_ok=True)
    book = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell('path = "in.txt"\npause_s = 0', metadata={"tags": ["parameters"]}),
        nbformat.v4.new_code_cell(body)])
    book.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(book, folder / f"{name}.ipynb")


@pytest.fixture()
def report_dirs(tmp_path) -> tuple[Path, Path]:
    """(notebooks, out) folders: a notebook `r` that prints the text of `path` after `pause_s`, and the previous
    report's outputs in `out`."""
    notebooks, out = tmp_path / "notebooks", tmp_path / "out"
    _notebook(notebooks, "r", "import time\ntime.sleep(pause_s)\nprint(open(path).read())")
    out.mkdir()
    (out / "r.ipynb").write_text("previous notebook")
    (out / "r.html").write_text("previous html")
    return notebooks, out


def _previous_kept(out: Path) -> None:
    assert (out / "r.ipynb").read_text() == "previous notebook" and (out / "r.html").read_text() == "previous html"
    assert sorted(os.listdir(out)) == ["r.html", "r.ipynb"]


def test_a_misspelt_report_parameter_is_refused_before_running(report_dirs):
    notebooks, out = report_dirs
    line = refused("report", "r", "-p", "paht=x", "--notebooks", notebooks, "--out-dir", out)
    assert "no parameter 'paht' (did you mean 'path'?)" in line and "r.ipynb" in line
    _previous_kept(out)


def test_a_failing_report_is_one_line_and_keeps_both_previous_files(report_dirs, tmp_path):
    notebooks, out = report_dirs
    line = refused("report", "r", "-p", f"path={tmp_path / 'nope'}", "--notebooks", notebooks, "--out-dir", out)
    assert "FileNotFoundError" in line and "nope" in line and "the previous report is kept" in line
    _previous_kept(out)
    (tmp_path / "in.txt").write_text("fresh")
    code, _, err = cli("report", "r", "-p", f"path={tmp_path / 'in.txt'}", "--notebooks", notebooks, "--out-dir", out)
    assert code == 0, err
    assert "fresh" in (out / "r.html").read_text() and "fresh" in (out / "r.ipynb").read_text()


def test_a_killed_report_keeps_both_previous_files(report_dirs, tmp_path):
    notebooks, out = report_dirs
    (tmp_path / "in.txt").write_text("fresh")
    run = _diffslam("report", "r", "-p", f"path={tmp_path / 'in.txt'}", "-p", "pause_s=60", "--notebooks",
                    notebooks, "--out-dir", out, start_new_session=True)
    try:
        _wait_for(lambda: any(".tmp" in name for name in os.listdir(out)), what="the report's temporary notebook")
    finally:
        os.killpg(run.pid, signal.SIGKILL)  # the command and its kernel
        run.communicate()
    assert (out / "r.ipynb").read_text() == "previous notebook" and (out / "r.html").read_text() == "previous html"


def test_a_full_disk_during_a_report_keeps_both_previous_files(report_dirs, tmp_path, monkeypatch):
    notebooks, out = report_dirs
    (tmp_path / "in.txt").write_text("fresh")
    _full_disk(monkeypatch, ".html")
    line = refused("report", "r", "-p", f"path={tmp_path / 'in.txt'}", "--notebooks", notebooks, "--out-dir", out)
    assert "r.html: cannot write it (No space left on device)" in line
    _previous_kept(out)


def test_a_killed_writers_temporary_file_is_removed_by_the_next_write(tmp_path):
    """A SIGKILLed writer leaves `.<name>.<pid>.tmp<suffix>`: the next write removes it, not a running writer's."""
    from diffslam.atomic import write_json

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / f".m.json.{int(dead.stdout)}.tmp.json").write_text("{")
    writer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / f".m.json.{writer.pid}.tmp.json").write_text("{")
        write_json(tmp_path / "m.json", {"a": 1})
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["m.json", f".m.json.{writer.pid}.tmp.json"])
    finally:
        writer.kill()
        writer.wait()


def test_report_parameters_are_read_from_the_cell_whatever_its_comments(tmp_path):
    import nbformat

    from diffslam.errors import ParamsError
    from diffslam.reports.render import check_parameters

    book = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        'root = "data"  # a path\nfigure_dir = ""  # where to save them ("" = nowhere)\nseed: int = 0',
        metadata={"tags": ["parameters"]})])
    nbformat.write(book, tmp_path / "n.ipynb")
    check_parameters(tmp_path / "n.ipynb", {"figure_dir": "x", "seed": 1, "root": "r"})
    with pytest.raises(ParamsError, match="no parameter 'sead' \\(did you mean 'seed'\\?\\)"):
        check_parameters(tmp_path / "n.ipynb", {"sead": 1})
