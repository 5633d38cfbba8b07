"""The odometry pool: each sequence's poses whatever runs beside it and whichever worker runs it, for both of
Table 3's odometries, and a bad sequence's own error from its future."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.range_data import make_sequence

from diffslam.cpu_pin import THREADS_MARKER
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.experiments.dslr.config import FrameIcpParams, KissIcpParams
from diffslam.experiments.dslr.frame_icp import frame_icp_poses
from diffslam.experiments.dslr.kiss_icp import kiss_icp_poses
from diffslam.experiments.dslr.odometry_pool import OdometryPool


@pytest.mark.slow  # starts four worker processes
def test_the_pool_gives_each_sequence_its_own_poses_whatever_runs_beside_it_and_names_the_bad_one(monkeypatch):
    """Two worker processes (each on one thread, as under the pin) return the same bytes for a sequence whichever
    worker runs it and whatever runs beside it, the caller's poses up to the libraries' reduction order (this
    test process ran them on every core before); a sequence with a bad scan raises its own error from
    `result()`."""
    monkeypatch.setenv(THREADS_MARKER, "1")
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # Open3D's OpenMP loops, as the pin sets them
    rng = np.random.default_rng(3)
    seq = make_sequence("a", 4, projection=SphericalProjection.uniform(32, 4.0, -20.0, 512))
    scans = [seq.static[:, ..., :3], seq.dynamic[:, ..., :3], seq.static[::-1, ..., :3] + rng.normal(0, 0.02)]
    odometries = ((kiss_icp_poses, KissIcpParams(voxel_size_m=0.5)), (frame_icp_poses, FrameIcpParams()))
    runs = []
    for order in (scans, scans[::-1]):
        with OdometryPool(workers=2) as pool:
            futures = [pool.submit(fn, s, params, f"sequence {i}") for i, s in enumerate(order)
                       for fn, params in odometries]
            bad = pool.submit(frame_icp_poses, np.zeros((2, 10, 3)), FrameIcpParams(), "empty")
            runs.append([f.result() for f in futures])
            with pytest.raises(DataError, match="scan 0 holds no points"):
                bad.result()
    again = [pose for i in range(len(scans))[::-1] for pose in runs[1][2 * i:2 * i + 2]]
    for k, (pose, repeat) in enumerate(zip(runs[0], again, strict=True)):
        assert np.array_equal(pose, repeat), k
        fn, params = odometries[k % 2]
        assert np.allclose(pose, fn(scans[k // 2], params, progress=False), atol=1e-6)
    assert not np.allclose(runs[0][0], runs[0][4], atol=1e-3)  # the sequences differ: each got its own


def test_one_worker_runs_in_the_caller_and_keeps_the_error_for_result():
    seq = make_sequence("a", 3, projection=SphericalProjection.uniform(32, 4.0, -20.0, 512))
    with OdometryPool(workers=1) as pool:
        good = pool.submit(frame_icp_poses, seq.static[..., :3], FrameIcpParams(), "good")
        bad = pool.submit(frame_icp_poses, np.zeros((2, 10, 3)), FrameIcpParams(), "empty")
    assert good.result().shape == (3, 4, 4)
    with pytest.raises(DataError, match="scan 0 holds no points"):
        bad.result()
