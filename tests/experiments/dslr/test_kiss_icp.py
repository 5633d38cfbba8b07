"""KISS-ICP navigation: motion recovered on real KITTI scans, no motion on repeated scans, bad scans named, the
sequences of a pool independent of each other."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.range_data import make_sequence

from diffslam.cpu_pin import THREADS_MARKER
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import NavigationParams
from diffslam.experiments.dslr.kiss_icp import KissPool, kiss_icp_poses

KITTI = Path(__file__).resolve().parents[4] / "shared" / "data" / "kitti-velodyne-sample"


@pytest.mark.skipif(not KITTI.is_dir(), reason="shared KITTI sample absent")
def test_kitti_sample_moves_forward_about_0_7_m_a_frame():
    scans = [np.fromfile(f, dtype=np.float32).reshape(-1, 4)[:, :3] for f in sorted(KITTI.glob("*.bin"))]
    poses = kiss_icp_poses(scans, NavigationParams())
    assert np.allclose(poses[0], np.eye(4))
    steps = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    assert np.all((steps > 0.5) & (steps < 0.9))


def test_repeated_scan_stays_at_the_origin():
    seq = make_sequence("a", 1, projection=SphericalProjection.uniform(32, 4.0, -20.0, 512))
    poses = kiss_icp_poses([seq.static[0, ..., :3]] * 5, NavigationParams(voxel_size_m=0.5))
    assert poses.shape == (5, 4, 4)
    assert np.allclose(poses, np.eye(4), atol=1e-3)


def test_bad_scans_are_named():
    good = np.random.default_rng(0).normal(size=(100, 3)) * 10
    with pytest.raises(DataError, match="scan 1 holds no points"):
        kiss_icp_poses([good, np.zeros((5, 3))], NavigationParams())
    bad = good.copy()
    bad[3, 1] = np.inf
    with pytest.raises(DataError, match="scan 0 holds NaN"):
        kiss_icp_poses([bad], NavigationParams())


@pytest.mark.slow  # starts four worker processes
def test_the_pool_gives_each_sequence_its_own_poses_whatever_runs_beside_it_and_names_the_bad_one(monkeypatch):
    """Two worker processes (each on one thread, as under the pin) return the same bytes for a sequence whichever
    worker runs it and whatever runs beside it, the caller's poses up to TBB's reduction order (this test
    process ran KISS-ICP on every core before); a sequence with a bad scan raises its own error from `result()`."""
    monkeypatch.setenv(THREADS_MARKER, "1")
    rng = np.random.default_rng(3)
    seq = make_sequence("a", 4, projection=SphericalProjection.uniform(32, 4.0, -20.0, 512))
    scans = [seq.static[:, ..., :3], seq.dynamic[:, ..., :3], seq.static[::-1, ..., :3] + rng.normal(0, 0.02)]
    params = NavigationParams(voxel_size_m=0.5)
    runs = []
    for order in (scans, scans[::-1]):
        with KissPool(params, workers=2) as pool:
            futures = [pool.submit(s, f"sequence {i}") for i, s in enumerate(order)]
            bad = pool.submit(np.zeros((2, 10, 3)), "empty")
            runs.append([f.result() for f in futures])
            with pytest.raises(DataError, match="scan 0 holds no points"):
                bad.result()
    for pose, again, scan in zip(runs[0], runs[1][::-1], scans, strict=True):
        assert np.array_equal(pose, again)
        assert np.allclose(pose, kiss_icp_poses(scan, params), atol=1e-6)
    assert not np.allclose(runs[0][0], runs[0][2], atol=1e-3)  # the sequences differ: each got its own
