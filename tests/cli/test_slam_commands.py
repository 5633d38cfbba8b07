"""The odometry commands on files: register, odometry, traj-metrics, chamfer, and one-line errors."""

import json
import sys

import numpy as np
import open3d as o3d
import pytest

from diffslam.cli import main


def _scene(n: int = 600, seed: int = 0) -> np.ndarray:
    """Points on a floor, two walls and a box: a cloud that constrains all six degrees of freedom."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(size=(4, n, 2))
    floor = np.c_[u[0] * 16 - 8, np.full(n, -1.7)]
    wall_x = np.c_[np.full(n, 7.0), u[1, :, 0] * 16 - 8, u[1, :, 1] * 4 - 1.7]
    wall_y = np.c_[u[2, :, 0] * 16 - 8, np.full(n, -6.0), u[2, :, 1] * 4 - 1.7]
    box = np.c_[np.full(n, 2.0), u[3, :, 0] * 2 + 1, u[3, :, 1] * 2 - 1.7]
    return np.vstack((floor, wall_x, wall_y, box)).astype(np.float32)


def _motion(yaw: float, t) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    T[:3, 3] = t
    return T


def _moved(points: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Points as seen from a sensor at pose T of the points' frame."""
    inv = np.linalg.inv(T)
    return (points @ inv[:3, :3].T + inv[:3, 3]).astype(np.float32)


def _run(monkeypatch, capsys, *args) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["diffslam", *map(str, args)])
    with pytest.raises(SystemExit) as exit_info:
        main()
    out = capsys.readouterr()
    return exit_info.value.code or 0, out.out, out.err


def test_register_recovers_a_known_transform(tmp_path, monkeypatch, capsys):
    target = _scene()
    truth = _motion(0.1, [0.5, -0.2, 0.05])
    np.save(tmp_path / "target.npy", target)
    source4 = np.c_[_moved(target, truth), np.zeros(len(target), np.float32)]
    source4.tofile(tmp_path / "source.bin")
    code, out, _ = _run(monkeypatch, capsys, "register", tmp_path / "source.bin", tmp_path / "target.npy", "--json")
    assert code == 0
    result = json.loads(out)
    assert np.allclose(np.array(result["transform"]), truth, atol=1e-4)
    assert result["iterations"] == 10 and result["error_m2"] < 1e-8
    code, out, _ = _run(monkeypatch, capsys, "register", tmp_path / "source.bin", tmp_path / "target.npy")
    assert code == 0 and np.allclose(np.loadtxt(out.splitlines()), truth, atol=1e-4)


def test_odometry_then_traj_metrics(tmp_path, monkeypatch, capsys):
    world = _scene(seed=1)
    scans = tmp_path / "scans"
    scans.mkdir()
    poses = [_motion(0.03 * i, [0.4 * i, 0.05 * i * i, 0.0]) for i in range(4)]
    for i, pose in enumerate(poses):
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(_moved(world, pose).astype(np.float64)))
        o3d.io.write_point_cloud(str(scans / f"{i:03d}.pcd"), cloud)
    out_file = tmp_path / "est.txt"
    code, _, _ = _run(monkeypatch, capsys, "odometry", scans, "--out", out_file)
    assert code == 0
    est = np.loadtxt(out_file)
    assert est.shape == (4, 12) and np.allclose(est[0], np.eye(4)[:3].reshape(-1))
    ref_file = tmp_path / "ref.txt"
    np.savetxt(ref_file, np.stack(poses)[:, :3].reshape(4, 12))
    code, out, _ = _run(monkeypatch, capsys, "traj-metrics", out_file, ref_file, "--align", "none", "--delta", "1")
    report = json.loads(out)
    assert code == 0 and report["ate_rmse_m"] < 1e-3 and report["rpe_rot_rmse_deg"] < 0.01
    assert {"rpe_trans_rmse_m", "ate_median_m", "rpe_rot_max_deg"} <= set(report)


def test_chamfer_of_files(tmp_path, monkeypatch, capsys):
    a = np.array([[1.0, 1.0, 1.0], [10.0, 1.0, 1.0], [1.0, 10.0, 1.0]], np.float32)
    np.save(tmp_path / "a.npy", a)
    np.save(tmp_path / "b.npy", a + np.float32(0.1))
    code, out, _ = _run(monkeypatch, capsys, "chamfer", tmp_path / "a.npy", tmp_path / "b.npy", "--variant", "mean")
    assert code == 0 and float(out) == pytest.approx(2 * 0.03, rel=1e-4)  # every NN is 0.1 * sqrt(3) away
    code, out, _ = _run(monkeypatch, capsys, "chamfer", tmp_path / "a.npy", tmp_path / "b.npy")
    assert code == 0 and float(out) == pytest.approx(6 * 0.03, rel=1e-4)


@pytest.mark.parametrize("problem", ["missing", "truncated", "nan", "shape", "format"])
def test_bad_files_give_one_line_errors(tmp_path, monkeypatch, capsys, problem):
    good = tmp_path / "good.npy"
    np.save(good, _scene(20))
    bad = tmp_path / {"truncated": "bad.bin", "format": "bad.xyz"}.get(problem, "bad.npy")
    if problem == "truncated":
        bad.write_bytes(b"\0" * 10)
    elif problem == "nan":
        arr = _scene(20)
        arr[3, 1] = np.nan
        np.save(bad, arr)
    elif problem == "shape":
        np.save(bad, np.zeros((10, 2), np.float32))
    elif problem == "format":
        bad.write_text("1 2 3\n")
    code, _, err = _run(monkeypatch, capsys, "register", bad, good)
    assert code == 2
    assert err.count("\n") == 1 and str(bad) in err and err.startswith("diffslam: error:")


def _one_line_error(monkeypatch, capsys, *args) -> str:
    code, _, err = _run(monkeypatch, capsys, *args)
    assert code == 2 and err.startswith("diffslam: error:") and err.count("\n") == 1, err
    return err


def _trajectory(tmp_path, name, n=5, edit=None) -> str:
    rows = np.stack([_motion(0.05 * i, [i, 0.1 * i * i, 0])[:3].reshape(-1) for i in range(n)])
    lines = [" ".join(f"{v:.9f}" for v in row) for row in rows]
    if edit:
        edit(lines)
    (tmp_path / name).write_text("\n".join(lines) + "\n")
    return str(tmp_path / name)


def test_traj_metrics_errors_name_the_file_and_line(tmp_path, monkeypatch, capsys):
    ref = _trajectory(tmp_path, "ref.txt")

    def skew(lines):
        lines[2] = "1.999 " + lines[2].split(" ", 1)[1]

    def cut(lines):
        lines[3] = lines[3].rsplit(" ", 2)[0]

    err = _one_line_error(monkeypatch, capsys, "traj-metrics", _trajectory(tmp_path, "skew.txt", edit=skew), ref)
    assert "skew.txt: line 3: not a rigid transform" in err
    err = _one_line_error(monkeypatch, capsys, "traj-metrics", _trajectory(tmp_path, "cut.txt", edit=cut), ref)
    assert "cut.txt: line 4: 10 numbers, a kitti pose has 12" in err
    err = _one_line_error(monkeypatch, capsys, "traj-metrics", _trajectory(tmp_path, "short.txt", n=3), ref)
    assert "short.txt has 3 poses but" in err and "ref.txt has 5" in err
    (tmp_path / "q.tum").write_text("0 1 2 3 0 0 0 1\n1 1 2 3 0 0 0 2\n")
    err = _one_line_error(monkeypatch, capsys, "traj-metrics", tmp_path / "q.tum", tmp_path / "q.tum",
                          "--format", "tum")
    assert "q.tum: line 2: quaternion of norm 2" in err


@pytest.mark.parametrize(("voxel", "message"), [("1e-9", "--voxel 1e-09 is too small for"), ("-1", "--voxel: must"),
                                                ("nan", "--voxel: must")])
def test_bad_voxel_sizes_are_refused(tmp_path, monkeypatch, capsys, voxel, message):
    np.save(tmp_path / "a.npy", _scene(20))
    err = _one_line_error(monkeypatch, capsys, "register", tmp_path / "a.npy", tmp_path / "a.npy", "--voxel", voxel)
    assert message in err


@pytest.mark.parametrize(("values", "message"), [
    ([1.999, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0], "transform: not a rigid transform"),
    ([np.nan] + [0.0] * 15, "the transform holds NaN or inf"),
    ([-1.0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0], "det R = -1"),
])
def test_a_non_rigid_init_is_refused(tmp_path, monkeypatch, capsys, values, message):
    np.save(tmp_path / "a.npy", _scene(20))
    np.savetxt(tmp_path / "init.txt", np.array(values)[None])
    err = _one_line_error(monkeypatch, capsys, "register", tmp_path / "a.npy", tmp_path / "a.npy",
                          "--init", tmp_path / "init.txt")
    assert f"{tmp_path / 'init.txt'}: " in err and message in err


def test_chamfer_names_the_file_of_points_beyond_float32(tmp_path, monkeypatch, capsys):
    np.save(tmp_path / "a.npy", _scene(20))
    np.save(tmp_path / "big.npy", np.full((20, 3), 1e39))
    err = _one_line_error(monkeypatch, capsys, "chamfer", tmp_path / "a.npy", tmp_path / "big.npy")
    assert "big.npy: 20 point(s) lie beyond" in err
