"""Property tests of the command line: whatever the files and numbers given, a command either succeeds with
finite output or exits with status 2 and one line naming the problem; no other exception escapes `main`.

Bounded like `test_properties_readers` (derandomised, a fixed number of examples, no example database:
`helpers.properties`).
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np
from helpers.properties import bounded
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from diffslam.cli import main

BOUNDED = bounded(40)
FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-2, 2),
                   st.sampled_from([0.0, 1.0, -1.0, 1e-9, 1e39, 1e300]))


def _cli(*args) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `diffslam ARGS` run in this process through `main`."""
    out, err = io.StringIO(), io.StringIO()
    with mock.patch.object(sys, "argv", ["diffslam", *map(str, args)]), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        try:
            main()
            code = 0
        except SystemExit as stop:
            code = stop.code or 0
    return code, out.getvalue(), err.getvalue()


def _assert_clean(code: int, err: str) -> None:
    """Exit 0, or exit 2 with one error line, the last of stderr (progress bars may come before it)."""
    assert code in (0, 2), (code, err)
    if code == 2:
        lines = err.splitlines()
        assert lines[-1].startswith("diffslam: error:") and err.count("diffslam: error:") == 1, err


def _scene(n: int = 150) -> np.ndarray:
    """Points on a floor and two walls (a cloud that ICP can register)."""
    u = np.random.default_rng(0).uniform(size=(3, n, 2))
    floor = np.c_[u[0] * 10 - 5, np.full(n, -1.5)]
    wall_x = np.c_[np.full(n, 6.0), u[1, :, 0] * 10 - 5, u[1, :, 1] * 3 - 1.5]
    wall_y = np.c_[u[2, :, 0] * 10 - 5, np.full(n, -5.0), u[2, :, 1] * 3 - 1.5]
    return np.vstack((floor, wall_x, wall_y)).astype(np.float32)


def _trajectory_text(rows: list[list[float]]) -> str:
    return "".join(" ".join(repr(v) for v in row) + "\n" for row in rows)


def _rigid_rows(yaws: list[float]) -> list[list[float]]:
    rows = []
    for i, yaw in enumerate(yaws):
        pose = np.eye(4)
        pose[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        pose[:3, 3] = [i, 0.3 * i * i, 0.1 * i]
        rows.append(pose[:3].ravel().tolist())
    return rows


TRAJECTORY = st.one_of(
    st.lists(st.floats(-1, 1), min_size=1, max_size=8).map(lambda yaws: _trajectory_text(_rigid_rows(yaws))),
    st.lists(st.lists(FLOATS, min_size=12, max_size=12), min_size=0, max_size=5).map(_trajectory_text),
    st.lists(st.lists(FLOATS, min_size=8, max_size=8), min_size=0, max_size=5).map(_trajectory_text),
    st.text(max_size=80),
)


@BOUNDED
@given(TRAJECTORY, TRAJECTORY, st.sampled_from(["kitti", "tum", "x"]), st.sampled_from(["se3", "sim3", "origin",
                                                                                       "none", "y"]),
       st.integers(-1, 6))
def test_traj_metrics_never_escapes(est, ref, fmt, align, delta):
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "est.txt").write_text(est)
        (Path(folder) / "ref.txt").write_text(ref)
        code, out, err = _cli("traj-metrics", Path(folder) / "est.txt", Path(folder) / "ref.txt", "--format", fmt,
                              "--align", align, "--delta", delta)
    _assert_clean(code, err)
    if code == 0:
        report = json.loads(out)
        assert all(np.isfinite(v) for v in report.values() if isinstance(v, float))


INIT = st.one_of(
    st.lists(FLOATS, min_size=12, max_size=12),
    st.lists(FLOATS, min_size=16, max_size=16),
    st.lists(st.floats(-0.01, 0.01), min_size=12, max_size=12).map(  # a near-identity: rigid or not by a little
        lambda noise: (np.eye(4)[:3].ravel() + np.array(noise)).tolist()),
    st.lists(FLOATS, min_size=0, max_size=20),
)


@BOUNDED
@given(INIT, st.one_of(FLOATS, st.just(0.0)))
def test_register_never_escapes(init, voxel):
    with tempfile.TemporaryDirectory() as folder:
        scan = Path(folder) / "scan.npy"
        np.save(scan, _scene())
        (Path(folder) / "init.txt").write_text(" ".join(repr(v) for v in init) + "\n")
        code, out, err = _cli("register", scan, scan, "--init", Path(folder) / "init.txt", "--voxel", repr(voxel))
    _assert_clean(code, err)
    if code == 0:
        assert np.isfinite(np.loadtxt(out.splitlines())).all()


@BOUNDED
@given(st.one_of(hnp.arrays(np.float64, st.tuples(st.integers(0, 8), st.integers(2, 5)), elements=FLOATS),
                 hnp.arrays(np.float32, st.tuples(st.integers(1, 8), st.just(3)),
                            elements=st.floats(-10, 10, width=32)),
                 hnp.arrays(np.int16, st.tuples(st.integers(1, 4), st.just(4)))),
       st.sampled_from(["dslr", "mean"]))
def test_chamfer_never_escapes(array, variant):
    with tempfile.TemporaryDirectory() as folder:
        np.save(Path(folder) / "a.npy", _scene(10))
        np.save(Path(folder) / "b.npy", array)
        code, out, err = _cli("chamfer", Path(folder) / "a.npy", Path(folder) / "b.npy", "--variant", variant)
    _assert_clean(code, err)
    if code == 0:
        assert np.isfinite(float(out))


@bounded(20)
@given(st.lists(st.one_of(st.tuples(st.sampled_from([".bin", ".ply", ".pcd", ".npy"]), st.binary(max_size=120)),
                          st.just((".npy", None))),  # None: a valid scan
                min_size=0, max_size=3))
def test_odometry_never_escapes_on_any_scan_files(files):
    with tempfile.TemporaryDirectory() as folder:
        scans = Path(folder) / "scans"
        scans.mkdir()
        np.save(scans / "0000.npy", _scene())
        for i, (suffix, content) in enumerate(files, start=1):
            if content is None:
                np.save(scans / f"{i:04d}{suffix}", _scene() + np.float32(0.05 * i))
            else:
                (scans / f"{i:04d}{suffix}").write_bytes(content)
        out_file = Path(folder) / "poses.txt"
        out_file.write_text("previous\n")
        code, _, err = _cli("odometry", scans, "--out", out_file)
        _assert_clean(code, err)
        if code == 2:  # a failed run leaves the previous output as it was
            assert out_file.read_text() == "previous\n"
        else:
            poses = np.loadtxt(out_file, ndmin=2)
            assert poses.shape == (len(files) + 1, 12) and np.isfinite(poses).all()
