"""Property tests of the readers: for any bytes or array a reader returns finite, well-shaped data or raises a
`DataError` whose message starts with the file's path; no other exception escapes.

Bounded (derandomised, a fixed number of examples, no example database: `helpers.properties`) so that
`make test` stays fast and gives the same result on every run; `make test-fast` runs a quarter of the examples.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from helpers.properties import bounded
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from diffslam.data.benchmark import open_set
from diffslam.data.formats.dslr import load_dslr_block
from diffslam.data.formats.gndnet import load_gndnet_frames
from diffslam.data.formats.kitti import read_calib_tr, read_label
from diffslam.data.formats.kitti import read_poses as read_kitti_camera_poses
from diffslam.data.grid import GridSpec
from diffslam.data.projection import SphericalProjection
from diffslam.data.scan_io import read_scan
from diffslam.errors import DataError
from diffslam.metrics.trajectory import read_poses

BOUNDED = bounded(60)

NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                    st.sampled_from([0.0, 1.0, -1.0, 1e39, 1e-39, 1e300]))
WORDS = st.one_of(NUMBERS.map(str), st.sampled_from(["", "#", "x", "nan", "1e", "--", "\t", "0x1f", "１"]))


def _lines(width: st.SearchStrategy[int]) -> st.SearchStrategy[str]:
    """Text of lines of numbers (mostly), of `width` words each (mostly)."""
    line = width.flatmap(lambda n: st.lists(WORDS, min_size=n, max_size=n)).map(" ".join)
    return st.lists(line, min_size=0, max_size=6).map("\n".join)


def _ply_header(fmt: str, vertices: int, props: list[str]) -> bytes:
    lines = ["ply", f"format {fmt} 1.0", f"element vertex {vertices}"] + [f"property {p}" for p in props]
    return ("\n".join(lines + ["end_header"]) + "\n").encode()


PLY = st.one_of(
    st.binary(max_size=300),
    st.builds(lambda fmt, n, props, body: _ply_header(fmt, n, props) + body,
              st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian", "bogus"]),
              st.integers(-2, 12), st.sampled_from([["float x", "float y", "float z"], ["double x", "double y"],
                                                     ["float x", "float y", "float z", "uchar red"],
                                                     ["list uchar int vertex_indices", "float x"]]),
              st.one_of(st.binary(max_size=200), _lines(st.integers(0, 5)).map(str.encode))),
)


def _pcd(fmt: str, points: int, fields: str, body: bytes) -> bytes:
    n = len(fields.split())
    return (f"VERSION 0.7\nFIELDS {fields}\nSIZE {' '.join(['4'] * n)}\nTYPE {' '.join(['F'] * n)}\n"
            f"COUNT {' '.join(['1'] * n)}\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\n"
            f"DATA {fmt}\n").encode() + body


PCD = st.one_of(
    st.binary(max_size=300),
    st.builds(_pcd, st.sampled_from(["ascii", "binary", "binary_compressed", "bogus"]), st.integers(-1, 12),
              st.sampled_from(["x y z", "x y z intensity", "x y", "x y z rgb"]),
              st.one_of(st.binary(max_size=200), _lines(st.integers(0, 5)).map(str.encode))),
)


def _check(path: Path, read: Callable[[Path], np.ndarray], shape_ok: Callable[[np.ndarray], bool]) -> None:
    try:
        out = read(path)
    except DataError as err:
        assert str(err).startswith(str(path)), str(err)
        assert "\n" not in str(err)
        return
    assert isinstance(out, np.ndarray) and shape_ok(out), getattr(out, "shape", out)
    assert np.isfinite(out).all()


def _scan_ok(points: np.ndarray) -> bool:
    return points.dtype == np.float32 and points.ndim == 2 and points.shape[1] == 4 and len(points) >= 1


def _with_file(name: str, content: bytes, read, shape_ok) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(content)
        _check(path, read, shape_ok)


@BOUNDED
@given(st.binary(max_size=200))
def test_any_bin_bytes(content):
    _with_file("scan.bin", content, read_scan, _scan_ok)


@BOUNDED
@given(PLY)
def test_any_ply_bytes(content):
    _with_file("scan.ply", content, read_scan, _scan_ok)


@BOUNDED
@given(PCD)
def test_any_pcd_bytes(content):
    _with_file("scan.pcd", content, read_scan, _scan_ok)


@BOUNDED
@given(st.one_of(st.binary(max_size=300), st.binary(max_size=200).map(lambda b: b"\x93NUMPY\x01\x00" + b)))
def test_any_npy_bytes(content):
    _with_file("scan.npy", content, read_scan, _scan_ok)


ARRAYS = hnp.arrays(st.sampled_from([np.float16, np.float32, np.float64, np.int32, np.uint8, np.bool_,
                                     np.complex64, "<U3"]),
                    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=6))


@BOUNDED
@given(ARRAYS)
def test_any_npy_array(array):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "scan.npy"
        np.save(path, array)
        _check(path, read_scan, _scan_ok)


@BOUNDED
@given(st.one_of(st.binary(max_size=200), _lines(st.sampled_from([12, 11, 13])).map(str.encode)),
       st.sampled_from(["kitti", "tum"]))
def test_any_trajectory_file(content, fmt):
    def shape_ok(poses):
        return poses.ndim == 3 and poses.shape[1:] == (4, 4) and len(poses) >= 1

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "traj.txt"
        path.write_bytes(content)
        _check(path, lambda p: read_poses(p, fmt), shape_ok)


@BOUNDED
@given(st.lists(st.floats(-2, 2, allow_nan=False), min_size=12, max_size=12), st.sampled_from(["kitti", "tum"]))
def test_numeric_trajectories_are_rigid_or_refused(values, fmt):
    row = " ".join(map(str, values[:12 if fmt == "kitti" else 8]))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "traj.txt"
        path.write_text(f"{row}\n{row}\n")
        try:
            poses = read_poses(path, fmt)
        except DataError as err:
            assert str(err).startswith(str(path))
            return
        rot = poses[:, :3, :3]
        assert np.allclose(np.transpose(rot, (0, 2, 1)) @ rot, np.eye(3), atol=1e-9)
        assert np.allclose(np.linalg.det(rot), 1.0)


@BOUNDED
@given(st.binary(max_size=120))
def test_any_kitti_label_calib_and_pose_files(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "file.txt"
        path.write_bytes(content)
        _check(path, read_label, lambda labels: labels.ndim == 1)
        _check(path, read_calib_tr, lambda tr: tr.shape == (4, 4))
        calib = Path(folder) / "calib.txt"
        calib.write_text("Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n")
        _check(path, lambda p: read_kitti_camera_poses(p, calib), lambda poses: poses.shape[1:] == (4, 4))


@pytest.fixture(scope="module")
def tiny_set(tmp_path_factory) -> Path:
    """A one-sequence set written by hand (2 frames of a 2 x 8 range image): meta.json and a valid 0.npz."""
    root = tmp_path_factory.mktemp("bench")
    (root / "s").mkdir()
    meta = {"format_version": 1, "sensor": {"elevation_deg": [2.0, -2.0], "width": 8},
            "grid": {"x_min": -2.0, "x_max": 2.0, "y_min": -2.0, "y_max": 2.0, "cell": 1.0},
            "splits": {"test": ["0"]}, "frames": {"0": 2}}
    (root / "s" / "meta.json").write_text(json.dumps(meta))
    shape = (2, 2, 8)
    np.savez(root / "s" / "0.npz", dyn_range=np.ones(shape, np.float32), sta_range=np.ones(shape, np.float32),
             dyn_intensity=np.zeros(shape, np.uint8), sta_intensity=np.zeros(shape, np.uint8),
             labels=np.zeros(shape, np.int8), poses=np.tile(np.eye(4), (2, 1, 1)),
             elevation=np.zeros((2, 4, 4), np.float32))
    assert len(open_set(root, "s").load("0")) == 2
    return root


@BOUNDED
@given(data=st.data())
def test_any_npz_bytes_in_a_valid_set(tiny_set, data):
    good = (tiny_set / "s" / "0.npz").read_bytes()
    content = data.draw(st.one_of(
        st.binary(max_size=300),
        st.integers(0, len(good) - 1).map(lambda cut: good[:cut]),  # truncated
        st.tuples(st.integers(0, len(good) - 1), st.binary(min_size=1, max_size=8)).map(  # bytes overwritten
            lambda edit: good[:edit[0]] + edit[1] + good[edit[0] + len(edit[1]):])))
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        (root / "s").mkdir()
        (root / "s" / "meta.json").write_bytes((tiny_set / "s" / "meta.json").read_bytes())
        (root / "s" / "0.npz").write_bytes(content)
        try:
            seq = open_set(root, "s").load("0")
        except DataError as err:
            assert str(err).startswith(str(root / "s" / "0.npz")), str(err)
            return
        assert seq.dynamic.shape == (2, 2, 8, 5) and np.isfinite(seq.dynamic).all()


@BOUNDED
@given(st.binary(max_size=200))
def test_any_meta_json_bytes(tiny_set, content):
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        (root / "s").mkdir()
        (root / "s" / "meta.json").write_bytes(content)
        (root / "s" / "0.npz").write_bytes((tiny_set / "s" / "0.npz").read_bytes())
        try:
            open_set(root, "s")
        except DataError as err:
            assert str(err).startswith(str(root / "s")), str(err)


BLOCKS = hnp.arrays(st.sampled_from([np.float32, np.float64, np.int16, "<U2"]),
                    st.one_of(st.just((2, 4, 8, 4)), st.just((2, 2, 4, 8)), st.just((1, 4, 8, 4)),
                              hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=4)))


@BOUNDED
@given(BLOCKS, BLOCKS)
def test_any_dslr_block_pair(static, dynamic):
    projection = SphericalProjection.uniform(4, 2.0, -2.0, 8)
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        np.save(root / "s3.npy", static)
        np.save(root / "d3.npy", dynamic)
        try:
            seq = load_dslr_block(root, "3", projection, GridSpec())
        except DataError as err:
            assert str(err).startswith(str(root)), str(err)
            return
        assert seq.dynamic.shape[1:] == (4, 8, 5) and np.isfinite(seq.dynamic).all() and np.isfinite(seq.static).all()


@BOUNDED
@given(ARRAYS, st.one_of(ARRAYS, hnp.arrays(np.float64, st.just((100, 100)), elements=NUMBERS)))
def test_any_gndnet_frame(points, elevation):
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        (root / "reduced_velo").mkdir()
        (root / "gnd_labels").mkdir()
        np.save(root / "reduced_velo" / "000000.npy", points)
        np.save(root / "gnd_labels" / "000000.npy", elevation)
        try:
            frames = load_gndnet_frames(root)
        except DataError as err:
            assert str(err).startswith(str(root)), str(err)
            return
        assert np.isfinite(frames[0].points).all() and frames[0].elevation.shape == (100, 100)
        assert np.isfinite(frames[0].elevation).all()
