"""The frame-to-frame point-to-plane ICP of Table 3: motion recovered on real KITTI scans and on a synthetic
drive, no motion on repeated scans, co-moving points drag it, bad scans and bad settings named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from diffslam.errors import DataError
from diffslam.experiments.dslr.config import FrameIcpParams
from diffslam.experiments.dslr.frame_icp import frame_icp_poses

KITTI = Path(__file__).resolve().parents[4] / "shared" / "data" / "kitti-velodyne-sample"


def corridor(offset_x: float, rng: np.random.Generator, n: int = 6000) -> np.ndarray:
    """(n, 3) points of a static street (ground, two walls with pillars) seen from x = `offset_x`, sensor frame."""
    x = rng.uniform(-40, 40, n)
    kind = rng.integers(0, 3, n)
    y = np.where(kind == 0, rng.uniform(-8, 8, n), np.where(kind == 1, -8.0, 8.0))
    z = np.where(kind == 0, -1.7, rng.uniform(-1.7, 3.0, n))
    pillars = (kind > 0) & (np.mod(x, 6.0) < 1.0)
    y = np.where(pillars, y * 0.85, y)  # structure along the street, so that motion along it is observable
    return np.stack((x - offset_x, y, z), axis=1)


def test_a_synthetic_drive_is_recovered_step_by_step():
    rng = np.random.default_rng(0)
    scans = [corridor(0.8 * t, rng) for t in range(6)]
    poses = frame_icp_poses(scans, FrameIcpParams(), progress=False)
    assert poses.shape == (6, 4, 4) and np.allclose(poses[0], np.eye(4))
    assert np.allclose(poses[:, 0, 3], 0.8 * np.arange(6), atol=0.1)
    assert np.abs(poses[:, 1:3, 3]).max() < 0.1


def test_points_that_move_with_the_sensor_drag_the_estimate():
    """A block of points fixed in the sensor frame (a vehicle keeping pace) sits inside the gate in consecutive
    scans and pulls the estimate towards standing still: the failure Table 3's dynamic objects cause."""
    rng = np.random.default_rng(1)
    truck = np.stack(np.meshgrid(np.linspace(4, 14, 40), np.linspace(-2, 2, 20), np.linspace(-1.7, 2.0, 15)),
                     -1).reshape(-1, 3)
    clean = [corridor(0.8 * t, rng, 3000) for t in range(6)]
    dragged = [np.concatenate((scan, truck)) for scan in clean]
    travelled = [frame_icp_poses(s, FrameIcpParams(), progress=False)[-1, 0, 3] for s in (clean, dragged)]
    assert travelled[0] == pytest.approx(4.0, abs=0.3)
    assert travelled[1] < travelled[0] - 0.5


@pytest.mark.skipif(not KITTI.is_dir(), reason="shared KITTI sample absent")
def test_kitti_sample_moves_forward_about_0_7_m_a_frame():
    scans = [np.fromfile(f, dtype=np.float32).reshape(-1, 4)[:, :3] for f in sorted(KITTI.glob("*.bin"))]
    steps = np.linalg.norm(np.diff(frame_icp_poses(scans, FrameIcpParams(), progress=False)[:, :3, 3], axis=0),
                           axis=1)
    assert np.all((steps > 0.5) & (steps < 0.9))


def test_repeated_scan_stays_at_the_origin():
    scan = corridor(0.0, np.random.default_rng(2))
    assert np.allclose(frame_icp_poses([scan] * 4, FrameIcpParams(), progress=False), np.eye(4), atol=1e-6)


def test_bad_scans_and_settings_are_named():
    good = corridor(0.0, np.random.default_rng(3))
    with pytest.raises(DataError, match="scan 1 holds no points"):
        frame_icp_poses([good, np.zeros((5, 3))], FrameIcpParams(), progress=False)
    with pytest.raises(DataError, match=r"scan 0 holds 1 points within 2-80 m"):
        frame_icp_poses([np.array([[0.5, 0.0, 0.0]] * 3 + [[10.0, 0, 0]])], FrameIcpParams(), progress=False)
    bad = good.copy()
    bad[3, 1] = np.nan
    with pytest.raises(DataError, match="scan 0 holds NaN"):
        frame_icp_poses([bad], FrameIcpParams(), progress=False)
    with pytest.raises(ValidationError, match="min_range_m 90 must be below max_range_m 80"):
        FrameIcpParams(min_range_m=90.0)
