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
