"""Real-format loaders: KITTI/SemanticKITTI, GndNet's processed npy and DSLR's blocks, on the shared samples
(skipped when absent) and on small files written in each format."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from diffslam.data.benchmark import open_set
from diffslam.data.formats.dslr import load_dslr_block
from diffslam.data.formats.gndnet import LIDAR_HEIGHT_M, load_gndnet_frames
from diffslam.data.formats.kitti import load_kitti_frames, load_kitti_sequence, read_poses
from diffslam.data.frame import DYNAMIC, GROUND, STATIC, UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.data.prepare import prepare
from diffslam.data.projection import SphericalProjection
from diffslam.data.scan_io import read_scan
from diffslam.errors import DataError
from diffslam.experiments.catalogue import load_params

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"
KITTI_SAMPLE = SHARED / "kitti-velodyne-sample"
GNDNET_SAMPLE = SHARED / "gndnet-sample"
HDL64 = SphericalProjection.uniform(64, 2.0, -24.8, 512)


@pytest.mark.skipif(not KITTI_SAMPLE.is_dir(), reason="shared KITTI sample absent")
def test_kitti_sample_scans_load_and_organise():
    scans = sorted(KITTI_SAMPLE.glob("*.bin"))
    assert len(scans) == 6
    points = read_scan(scans[0])
    assert points.dtype == np.float32 and points.shape[1] == 4 and len(points) > 100_000
    from diffslam.data.organise import to_range_image

    image, _ = to_range_image(points, HDL64)
    assert image.shape == (64, 512, 5)
    assert (image[..., 3] > 0).mean() > 0.7  # a real HDL-64 sweep fills most pixels


@pytest.mark.skipif(not GNDNET_SAMPLE.is_dir(), reason="shared GndNet sample absent")
def test_gndnet_sample_ground_points_lie_near_the_elevation_grid():
    frames = load_gndnet_frames(GNDNET_SAMPLE)
    assert len(frames) == 5
    grid = GridSpec()
    for f in frames:
        assert f.points.shape == (100_000, 4) and f.elevation.shape == (100, 100)
        # the lowest points of each cell are ground: they sit on the grid's surface (the sensor frame)
        ix, iy, inside = grid.cell_index(f.points)
        cell = ix[inside] * 100 + iy[inside]
        z = f.points[inside, 2]
        lowest = np.full(100 * 100, np.inf)
        np.minimum.at(lowest, cell, z)
        seen = np.isfinite(lowest)
        err = lowest[seen] - f.elevation.ravel()[seen]
        assert np.median(np.abs(err)) < 0.15
        assert abs(np.median(f.elevation) + LIDAR_HEIGHT_M) < 0.5


def _kitti_tree(root: Path, n: int = 3) -> tuple[np.ndarray, np.ndarray]:
    seq = root / "sequences" / "05"
    (seq / "velodyne").mkdir(parents=True)
    (seq / "labels").mkdir()
    rng = np.random.default_rng(0)
    az = rng.uniform(-np.pi, np.pi, 400)
    el = np.deg2rad(rng.uniform(-24, 1.5, 400))
    r = rng.uniform(3, 40, 400)
    xyz = np.stack((r * np.cos(el) * np.cos(az), r * np.cos(el) * np.sin(az), r * np.sin(el)), 1)
    points = np.concatenate((xyz, rng.uniform(0, 1, (400, 1))), 1).astype(np.float32)
    semantic = rng.choice([0, 40, 72, 10, 50, 252], 400).astype(np.uint32) | (7 << 16)
    for i in range(n):
        points.tofile(seq / "velodyne" / f"{i:06d}.bin")
        semantic.tofile(seq / "labels" / f"{i:06d}.label")
    tr = np.eye(4)
    tr[:3, :3] = [[0, -1, 0], [0, 0, -1], [1, 0, 0]]  # velodyne x forward -> camera z forward
    tr[:3, 3] = [0.1, -0.05, -0.3]
    cam = np.tile(np.eye(4), (n, 1, 1))
    cam[:, 2, 3] = np.arange(n) * 1.5  # driving forward along the camera's z
    np.savetxt(seq / "poses.txt", cam[:, :3].reshape(n, 12))
    (seq / "calib.txt").write_text("P0: " + " ".join(["0"] * 12) + "\nTr: " + " ".join(map(str, tr[:3].ravel())) + "\n")
    return points, semantic


def test_kitti_layout_labels_and_poses(tmp_path):
    points, semantic = _kitti_tree(tmp_path)
    frames = load_kitti_frames(tmp_path, "05")
    assert len(frames) == 3
    np.testing.assert_array_equal(frames[0].points, points)
    sem = semantic & 0xFFFF
    expect = np.select([np.isin(sem, [0]), np.isin(sem, [40, 72]), sem >= 252], [UNLABELLED, GROUND, DYNAMIC], STATIC)
    np.testing.assert_array_equal(frames[0].labels, expect)
    # camera motion along z is velodyne motion along x
    np.testing.assert_allclose(frames[2].pose[:3, 3] - frames[0].pose[:3, 3], [3.0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(frames[1].pose[:3, :3], np.eye(3), atol=1e-12)
    seq = load_kitti_sequence(tmp_path, "05", HDL64, GridSpec(), limit=2)
    assert seq.dynamic.shape == (2, 64, 512, 5) and np.isfinite(seq.poses).all()
    assert not (seq.static[..., 3][seq.labels == DYNAMIC]).any()
    assert np.isfinite(seq.elevation).any()


def test_kitti_bad_files_are_named(tmp_path):
    _kitti_tree(tmp_path)
    seq = tmp_path / "sequences" / "05"
    with pytest.raises(DataError, match="no sequence '07'"):
        load_kitti_frames(tmp_path, "07")
    (seq / "labels" / "000001.label").write_bytes(b"\0" * 8)
    with pytest.raises(DataError, match=r"000001.label: 2 labels for a scan of 400 points"):
        load_kitti_frames(tmp_path, "05")
    (seq / "calib.txt").write_text("P0: 1 2 3\n")
    with pytest.raises(DataError, match="calib.txt: no 'Tr:' line"):
        read_poses(seq / "poses.txt", seq / "calib.txt")


def _dslr_blocks(root: Path, polar: bool) -> np.ndarray:
    proj = SphericalProjection.uniform(16, 15.0, -15.0, 32)
    import torch

    ranges = np.random.default_rng(1).uniform(2, 30, (3, 16, 32))
    xyz = proj.unproject(torch.from_numpy(ranges)).numpy().astype(np.float32)
    for prefix, scale in (("s", 1.0), ("d", 0.9)):
        block = np.concatenate((xyz * scale, np.full((3, 16, 32, 1), 0.5, np.float32)), -1)
        if polar:
            block = np.stack((np.hypot(block[..., 0], block[..., 1]), block[..., 2]), 1)
        np.save(root / f"{prefix}3.npy", block)
    return xyz


@pytest.mark.parametrize("polar", [False, True])
def test_dslr_blocks_in_both_layouts(tmp_path, polar):
    xyz = _dslr_blocks(tmp_path, polar)
    proj = SphericalProjection.uniform(16, 15.0, -15.0, 32)
    seq = load_dslr_block(tmp_path, "3", proj, GridSpec())
    assert seq.dynamic.shape == (3, 16, 32, 5)
    np.testing.assert_allclose(seq.static[..., :3], xyz, atol=1e-4)
    np.testing.assert_allclose(seq.dynamic[..., 3], 0.9 * np.linalg.norm(xyz, axis=-1), rtol=1e-5)
    with pytest.raises(DataError, match=r"expected \(N, 64, 32, 4\) or \(N, 2, 64, 32\)"):
        load_dslr_block(tmp_path, "3", SphericalProjection.uniform(64, 2, -24.8, 32), GridSpec())
    with pytest.raises(DataError, match="s4.npy: no such DSLR block"):
        load_dslr_block(tmp_path, "4", proj, GridSpec())


def test_prepare_imports_real_sets(tmp_path):
    _kitti_tree(tmp_path / "kitti")
    (tmp_path / "dslr").mkdir()
    xyz = _dslr_blocks(tmp_path / "dslr", polar=False)
    sensor16 = {"beams": 16, "fov_up_deg": 15.0, "fov_down_deg": -15.0, "width": 32}
    params = {"data": {"root": str(tmp_path / "bench"),
                       "ard16": {"source": "dslr", "path": str(tmp_path / "dslr"), "sensor": sensor16,
                                 "splits": {"test": ["3"]}, "frames": {"test": 0}},
                       "kitti": {"source": "kitti", "path": str(tmp_path / "kitti"),
                                 "splits": {"test": ["05"]}, "frames": {"test": 2}}}}
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(params))
    prepare(load_params(tmp_path / "p.yaml").data, ("ard16", "kitti"))
    seq = open_set(tmp_path / "bench", "ard16").load("3")
    np.testing.assert_allclose(seq.static[..., :3], xyz, atol=1e-6)  # real points keep their exact xyz
    assert len(open_set(tmp_path / "bench", "kitti").load("05")) == 2


def test_a_failed_prepare_keeps_the_valid_set(tmp_path):
    _kitti_tree(tmp_path / "kitti")
    kitti = {"source": "kitti", "path": str(tmp_path / "kitti"), "splits": {"test": ["05"]}, "frames": {"test": 2}}
    params = {"data": {"root": str(tmp_path / "bench"), "kitti": kitti}}
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(params))
    prepare(load_params(tmp_path / "p.yaml").data, ("kitti",))
    before = {p.name: p.read_bytes() for p in (tmp_path / "bench" / "kitti").iterdir()}
    # a source that does not exist: refused before anything is touched, naming the key
    params["data"]["kitti"]["path"] = str(tmp_path / "nowhere")
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(params))
    with pytest.raises(DataError, match=r"nowhere: no such folder of kitti data \(data.kitti.path"):
        prepare(load_params(tmp_path / "p.yaml").data, ("kitti",))
    # a source that fails half-way (a truncated scan): the old set stays, no half-built folder is left
    params["data"]["kitti"]["path"] = str(tmp_path / "kitti")
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(params))
    (tmp_path / "kitti" / "sequences" / "05" / "velodyne" / "000001.bin").write_bytes(b"\0" * 10)
    with pytest.raises(DataError, match="000001.bin: truncated"):
        prepare(load_params(tmp_path / "p.yaml").data, ("kitti",))
    assert {p.name: p.read_bytes() for p in (tmp_path / "bench" / "kitti").iterdir()} == before
    assert sorted(p.name for p in (tmp_path / "bench").iterdir()) == ["kitti"]
    assert len(open_set(tmp_path / "bench", "kitti").load("05")) == 2
