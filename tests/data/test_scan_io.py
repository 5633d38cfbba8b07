"""read_scan: every supported format reads as (N, 4) float32, and every kind of bad file is a DataError
naming the file."""

import numpy as np
import open3d as o3d
import pytest

from diffslam.data.scan_io import read_scan
from diffslam.errors import DataError

POINTS = np.array([[1.0, 2.0, 3.0, 0.5], [-4.0, 0.5, -1.0, 0.25], [10.0, -3.0, 0.0, 1.0]], np.float32)


def test_bin_and_npy(tmp_path):
    POINTS.tofile(tmp_path / "a.bin")
    np.testing.assert_array_equal(read_scan(tmp_path / "a.bin"), POINTS)
    np.save(tmp_path / "b.npy", POINTS.astype(np.float64))
    out = read_scan(tmp_path / "b.npy")
    assert out.dtype == np.float32 and out.shape == (3, 4)
    np.save(tmp_path / "c.npy", POINTS[:, :3])
    np.testing.assert_array_equal(read_scan(tmp_path / "c.npy")[:, 3], 0)


@pytest.mark.parametrize("suffix", [".ply", ".pcd"])
def test_open3d_formats(tmp_path, suffix):
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(POINTS[:, :3].astype(np.float64)))
    o3d.io.write_point_cloud(str(tmp_path / f"a{suffix}"), cloud)
    out = read_scan(tmp_path / f"a{suffix}")
    np.testing.assert_allclose(out[:, :3], POINTS[:, :3], atol=1e-5)


def _bad_nan(path):
    bad = POINTS.copy()
    bad[1, 2] = np.nan
    bad.tofile(path)


@pytest.mark.parametrize(
    ("name", "write", "message"),
    [
        ("missing.bin", lambda p: None, "no such scan file"),
        ("trunc.bin", lambda p: p.write_bytes(POINTS.tobytes()[:-3]), "not a multiple of 16"),
        ("nan.bin", _bad_nan, "NaN or inf"),
        ("empty.bin", lambda p: p.write_bytes(b""), "empty scan"),
        ("shape.npy", lambda p: np.save(p, np.zeros((4, 2), np.float32)), r"expected points of shape \(N, 4\)"),
        ("dtype.npy", lambda p: np.save(p, np.zeros((4, 4), np.int32)), "floating-point"),
        ("inf.npy", lambda p: np.save(p, np.full((2, 4), np.inf)), "NaN or inf"),
        ("junk.npy", lambda p: p.write_bytes(b"junk"), "not a readable .npy"),
        ("scan.xyz", lambda p: p.write_text("1 2 3"), "unknown scan format"),
        ("empty.ply", lambda p: p.write_text("ply\nformat ascii 1.0\nelement vertex 0\nend_header\n"), "empty scan"),
    ],
)
def test_bad_scans_name_the_file(tmp_path, name, write, message):
    path = tmp_path / name
    write(path)
    with pytest.raises(DataError, match=message) as err:
        read_scan(path)
    assert name in str(err.value)


def _ply(vertices: int, rows: list[str]) -> str:
    header = f"ply\nformat ascii 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n"
    return header + "end_header\n" + "".join(r + "\n" for r in rows)


def _binary_ply(vertices: int, data: bytes) -> bytes:
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n"
              "property float z\nend_header\n")
    return header.encode() + data


def _pcd(points: int, data: str, body: bytes) -> bytes:
    header = (f"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {points}\nHEIGHT 1\n"
              f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n")
    return header.encode() + body


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("trunc_ascii.ply", _ply(10, ["1 2 3"]).encode(), "announces 10 vertices, the file has 1 data lines"),
        ("trunc_binary.ply", _binary_ply(10, POINTS[:1, :3].tobytes()), r"announces 10 vertices \(120 bytes\)"),
        ("cut_line.ply", _ply(2, ["1 2 3", "4 5"]).encode(), "data line 2: 2 numbers"),
        ("words.ply", _ply(1, ["1 two 3"]).encode(), "data line 1: not numbers"),
        ("no_end.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n", "no 'end_header' line"),
        ("no_xyz.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float q\nend_header\n1\n", "no x, y, z"),
        ("count.ply", b"ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "'-3' is not a count"),
        ("trunc_binary.pcd", _pcd(10, "binary", POINTS[:1, :3].tobytes()), r"announces 10 points \(120 bytes\)"),
        ("trunc_ascii.pcd", _pcd(3, "ascii", b"1 2 3\n4 5 6\n"), "announces 3 points, the file has 2"),
        ("cut_line.pcd", _pcd(2, "ascii", b"1 2 3\n4 5\n"), "data line 2: 2 numbers"),
        ("compressed.pcd", _pcd(10, "binary_compressed", b"\x05\0\0\0"), "truncated or corrupt compressed"),
        ("nan.pcd", _pcd(1, "ascii", b"1 nan 3\n"), "NaN or inf"),
        ("huge.npy", None, "beyond 1e\\+09 m"),
        ("overflow.npy", None, "beyond the float32 range"),
    ],
)
def test_truncated_or_corrupt_clouds_are_refused_naming_the_file(tmp_path, name, content, message):
    path = tmp_path / name
    if name == "huge.npy":
        np.save(path, np.array([[1e12, 0, 0, 0]]))
    elif name == "overflow.npy":
        np.save(path, np.array([[1.0, 0, 0, 1e39]]))
    else:
        path.write_bytes(content)
    with pytest.raises(DataError, match=message) as err:
        read_scan(path)
    assert str(err.value).startswith(str(path))


def test_complete_hand_written_clouds_read_exactly(tmp_path):
    (tmp_path / "a.ply").write_text(_ply(2, ["1 2 3", "4 5 6"]))
    (tmp_path / "b.ply").write_bytes(_binary_ply(3, POINTS[:, :3].tobytes()))
    (tmp_path / "c.pcd").write_bytes(_pcd(3, "binary", POINTS[:, :3].tobytes()))
    np.testing.assert_array_equal(read_scan(tmp_path / "a.ply")[:, :3], [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(read_scan(tmp_path / "b.ply")[:, :3], POINTS[:, :3])
    np.testing.assert_array_equal(read_scan(tmp_path / "c.pcd")[:, :3], POINTS[:, :3])
