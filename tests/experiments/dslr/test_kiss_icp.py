"""KISS-ICP navigation: motion recovered on real KITTI scans, no motion on repeated scans, bad scans named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.range_data import make_sequence

from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import KissIcpParams
from diffslam.experiments.dslr.kiss_icp import kiss_icp_poses

KITTI = Path(__file__).resolve().parents[4] / "shared" / "data" / "kitti-velodyne-sample"


@pytest.mark.skipif(not KITTI.is_dir(), reason="shared KITTI sample absent")
def test_kitti_sample_moves_forward_about_0_7_m_a_frame():
    scans = [np.fromfile(f, dtype=np.float32).reshape(-1, 4)[:, :3] for f in sorted(KITTI.glob("*.bin"))]
    poses = kiss_icp_poses(scans, KissIcpParams())
    assert np.allclose(poses[0], np.eye(4))
    steps = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    assert np.all((steps > 0.5) & (steps < 0.9))


def test_repeated_scan_stays_at_the_origin():
    seq = make_sequence("a", 1, projection=SphericalProjection.uniform(32, 4.0, -20.0, 512))
    poses = kiss_icp_poses([seq.static[0, ..., :3]] * 5, KissIcpParams(voxel_size_m=0.5))
    assert poses.shape == (5, 4, 4)
    assert np.allclose(poses, np.eye(4), atol=1e-3)


def test_bad_scans_are_named():
    good = np.random.default_rng(0).normal(size=(100, 3)) * 10
    with pytest.raises(DataError, match="scan 1 holds no points"):
        kiss_icp_poses([good, np.zeros((5, 3))], KissIcpParams())
    bad = good.copy()
    bad[3, 1] = np.inf
    with pytest.raises(DataError, match="scan 0 holds NaN"):
        kiss_icp_poses([bad], KissIcpParams())
