"""Trajectory metrics: known errors, alignment modes, RPE delta, file round trip and bad files."""

import math

import numpy as np
import pytest

from diffslam.errors import DataError
from diffslam.metrics.trajectory import ate, read_poses, rpe, trajectory_report, write_kitti_poses


def _yaw_pose(yaw: float, xyz) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    T[:3, 3] = xyz
    return T


def _line(n: int = 10, step: float = 1.0) -> np.ndarray:
    """A curved, slightly climbing path (Umeyama alignment needs positions that are not collinear)."""
    return np.stack([_yaw_pose(0.05 * i, [step * i, 0.1 * i * i, 0.02 * i]) for i in range(n)])


def test_constant_offset_is_removed_by_se3_alignment_only():
    ref = _line()
    est = ref.copy()
    est[:, 1, 3] += 0.5
    assert math.isclose(ate(est, ref, "none")["trans"]["rmse"], 0.5, rel_tol=1e-9)
    assert ate(est, ref, "se3")["trans"]["rmse"] < 1e-9
    assert math.isclose(ate(est, ref, "origin")["trans"]["rmse"], 0.0, abs_tol=1e-9)


def test_sim3_alignment_removes_scale():
    ref = _line()
    est = ref.copy()
    est[:, :3, 3] *= 2.0
    assert ate(est, ref, "se3")["trans"]["rmse"] > 0.5
    assert ate(est, ref, "sim3")["trans"]["rmse"] < 1e-6


def test_rpe_of_a_rotation_bias_in_degrees():
    ref = _line()
    est = np.stack([_yaw_pose(0.06 * i, ref[i, :3, 3]) for i in range(10)])
    r = rpe(est, ref, delta=1)
    assert math.isclose(r["rot"]["mean"], math.degrees(0.01), rel_tol=1e-6)
    assert set(r["trans"]) == {"rmse", "mean", "median", "std", "min", "max"}
    assert rpe(est, ref, delta=3)["rot"]["mean"] == pytest.approx(math.degrees(0.03), rel=1e-6)


def test_report_keys_and_kitti_round_trip(tmp_path):
    ref = _line()
    path = tmp_path / "poses.txt"
    write_kitti_poses(path, ref)
    back = read_poses(path, "kitti")
    assert np.allclose(back, ref, atol=1e-8)
    report = trajectory_report(back, ref, "se3", 2)
    for key in ("ate_rmse_m", "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "ate_max_m", "rpe_rot_median_deg"):
        assert report[key] == pytest.approx(0.0, abs=1e-6)


def test_bad_trajectories_raise_data_error(tmp_path):
    with pytest.raises(DataError, match="no such trajectory file"):
        read_poses(tmp_path / "absent.txt")
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 3\n")
    with pytest.raises(DataError, match="bad.txt"):
        read_poses(bad)
    with pytest.raises(DataError, match="poses"):
        ate(_line(5), _line(6))
    with pytest.raises(DataError, match="collinear"):
        ate(np.stack([_yaw_pose(0.0, [i, 0, 0]) for i in range(5)]), _line(5), "se3")
    with pytest.raises(DataError, match="delta"):
        rpe(_line(5), _line(5), delta=5)
    nan = _line(5)
    nan[2, 0, 3] = np.nan
    with pytest.raises(DataError, match="NaN"):
        ate(nan, _line(5))


def test_tum_file_reads_as_poses(tmp_path):
    path = tmp_path / "traj.tum"
    # a 90 degree yaw about z at t = 1: quaternion (qx, qy, qz, qw) = (0, 0, sin 45, cos 45)
    path.write_text("0.0 1 2 3 0 0 0 1\n1.0 4 5 6 0 0 0.7071067811865476 0.7071067811865476\n")
    poses = read_poses(path, "tum")
    assert poses.shape == (2, 4, 4)
    assert np.allclose(poses[0, :3, 3], [1, 2, 3]) and np.allclose(poses[1, :2, :2], [[0, -1], [1, 0]])


def test_non_rigid_poses_are_data_errors_and_rounded_ones_are_projected():
    skew = _line(5)
    skew[2, 0, 0] = 1.999
    with pytest.raises(DataError, match="estimate: pose 2: not a rigid transform"):
        ate(skew, _line(5))
    with pytest.raises(DataError, match="est.txt: pose 2: not a rigid transform"):
        rpe(skew, _line(5), names=("est.txt", "ref.txt"))
    rounded = _line(5)
    rounded[:, :3, :3] = np.round(np.stack([_yaw_pose(0.3, [0, 0, 0])[:3, :3]] * 5), 4)
    assert ate(rounded, rounded, "none")["rot"]["max"] == pytest.approx(0.0, abs=1e-6)


def test_kitti_file_skips_comments_and_names_bad_lines(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("# a comment\n\n" + " ".join(map(str, np.eye(4)[:3].ravel())) + "\n1 2 x 4 5 6 7 8 9 10 11 12\n")
    with pytest.raises(DataError, match=r"t.txt: line 4: not numbers"):
        read_poses(path)
    path.write_text(" ".join(map(str, np.eye(4)[:3].ravel())) + "\n")
    assert read_poses(path).shape == (1, 4, 4)
