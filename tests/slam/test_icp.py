"""Point-to-plane soft-LM ICP (the 'torch' solver): known transforms recovered, agreement with Open3D on real
KITTI pairs, gradients against finite differences (unroll and implicit), association and normals (bad and
degenerate input on both solvers: test_icp_bad_input.py)."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers.room import random_pose, raycast

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.slam import association as association_module
from diffslam.slam import icp, se3
from diffslam.slam.association import ProjectiveIndex, organise
from diffslam.slam.normals import pca_normals, range_image_normals

KITTI = Path(__file__).resolve().parents[3] / "shared" / "data" / "kitti-velodyne-sample"
PROJ = SphericalProjection.uniform(32, 10.0, -30.0, 256)



def _errors(T: torch.Tensor, truth: torch.Tensor) -> tuple[float, float]:
    """(translation error m, rotation error deg) of T against the true transform."""
    E = se3.inverse(truth.to(T.dtype)) @ T
    return float(E[:3, 3].norm()), math.degrees(float(se3.so3_log(E[:3, :3]).norm()))


MOTIONS = [(0.05, 0.02), (0.1, 0.2), (0.2, 0.5), (0.3, 1.0)]


@pytest.mark.parametrize("association", ["projective", "nearest"])
@pytest.mark.parametrize("gate", ["paper", "accept"])
def test_organised_icp_recovers_known_motions(gate, association):
    """Organised scans ray-cast from two poses (different sampling of the same room), batched. Nearest-
    neighbour pairs of two samplings of a sparse 32-beam room bias the rotation slightly (up to ~0.2 deg),
    and from 0.3 rad on they fall into a local minimum (26 cm, 1.6 deg) where projective pairs do not; scan
    rotations of driving data at 10 Hz stay far below that (see IcpParams.association)."""
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ)
    motions = MOTIONS if association == "projective" else MOTIONS[:3]
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate(motions)]
    sources = torch.stack([raycast(p, PROJ) for p in truths]).float()
    params = IcpParams(solver="torch", iterations=30, max_distance=3.0, gate=gate, association=association,
                       organised_normals="differences")  # window normals: tests/test_slam_window.py
    result = icp(sources, target.float().expand(len(truths), -1, -1, -1), config=params, projection=PROJ)
    for T, truth in zip(result.transform, truths, strict=True):
        dt, dr = _errors(T, truth)
        assert dt < 0.01 and dr < (0.1 if association == "projective" else 0.25), (dt, dr)


def test_nearest_neighbour_icp_recovers_known_motions_exactly():
    """A cloud and a rigidly moved copy: the exact transform, for every motion of the range."""
    cloud = raycast(torch.eye(4, dtype=torch.float64), SphericalProjection.uniform(16, 10.0, -30.0, 128))
    cloud = cloud.reshape(-1, 3)
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate(MOTIONS)]
    sources = torch.stack([se3.transform_points(se3.inverse(p), cloud) for p in truths])
    params = IcpParams(solver="torch", iterations=30, max_distance=3.0)
    result = icp(sources, cloud.expand(len(truths), -1, -1), config=params)
    for T, truth in zip(result.transform, truths, strict=True):
        dt, dr = _errors(T, truth)
        assert dt < 1e-6 and dr < 1e-5, (dt, dr)
    assert (result.error < 1e-12).all()


@pytest.mark.parametrize("association", ["projective", "nearest"])
def test_each_pair_of_a_batch_is_registered_as_if_alone(association):
    """The iterations run on (3, B, N) coordinate planes; a batch of different pairs, weighted, must give
    each pair the transform, error, count and weight gradient of that pair registered alone."""
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ).float()
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate(MOTIONS[:3])]
    sources = torch.stack([raycast(p, PROJ) for p in truths]).float()
    weights = torch.rand(sources.shape[:-1], generator=torch.Generator().manual_seed(0))
    params = IcpParams(solver="torch", iterations=8, max_distance=3.0, association=association)
    w = weights.clone().requires_grad_(True)
    batch = icp(sources, target.expand(3, -1, -1, -1), w, config=params, projection=PROJ)
    batch.transform.sum().backward()
    for b in range(3):
        wb = weights[b:b + 1].clone().requires_grad_(True)
        alone = icp(sources[b:b + 1], target[None], wb, config=params, projection=PROJ)
        alone.transform.sum().backward()
        assert torch.allclose(batch.transform[b], alone.transform[0], atol=1e-5)
        assert torch.allclose(batch.error[b], alone.error[0], rtol=1e-4, atol=1e-7)
        assert torch.allclose(batch.correspondences[b], alone.correspondences[0], rtol=1e-5)
        assert torch.allclose(w.grad[b], wb.grad[0], rtol=1e-3, atol=1e-6)


def test_tolerance_stops_early_at_the_same_solution():
    """With a tolerance the soft LM stops once every pair's step is shorter than it: fewer iterations than
    the cap, the same converged transform; tolerance 0 always runs the cap (the paper's fixed count)."""
    cloud = raycast(torch.eye(4, dtype=torch.float64), SphericalProjection.uniform(16, 10.0, -30.0, 128))
    cloud = cloud.reshape(-1, 3)
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate(MOTIONS[:2])]
    sources = torch.stack([se3.transform_points(se3.inverse(p), cloud) for p in truths])
    targets = cloud.expand(len(truths), -1, -1)
    fixed = icp(sources, targets, config=IcpParams(solver="torch", iterations=30, max_distance=3.0))
    early = icp(sources, targets, config=IcpParams(solver="torch", iterations=30, max_distance=3.0, tolerance=1e-6))
    assert fixed.iterations == 30 and 1 < early.iterations < 30
    assert torch.allclose(early.transform, fixed.transform, atol=1e-5)
    for T, truth in zip(early.transform, truths, strict=True):
        dt, dr = _errors(T, truth)
        assert dt < 1e-5 and dr < 1e-4, (dt, dr)


def _kitti(index: int, voxel: float) -> np.ndarray:
    o3d = pytest.importorskip("open3d")
    points = np.fromfile(KITTI / f"{index:06d}.bin", dtype=np.float32).reshape(-1, 4)[:, :3]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    return np.asarray(cloud.voxel_down_sample(voxel).points)


@pytest.mark.skipif(not KITTI.is_dir(), reason="KITTI sample data absent")
def test_real_kitti_pair_agrees_with_open3d():
    import open3d as o3d

    src, tgt = _kitti(1, 0.6), _kitti(0, 0.6)
    a = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
    b = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(tgt))
    b.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(20))
    reg = o3d.pipelines.registration
    ref = reg.registration_icp(a, b, 1.0, np.eye(4), reg.TransformationEstimationPointToPlane(),
                               reg.ICPConvergenceCriteria(max_iteration=30)).transformation
    ours = icp(torch.from_numpy(src).float()[None], torch.from_numpy(tgt).float()[None],
               config=IcpParams(solver="torch", iterations=30)).transform[0]
    dt, dr = _errors(ours.double(), torch.tensor(np.array(ref)))
    assert dt < 0.02 and dr < 0.2, (dt, dr)
    assert 0.3 < float(ours[0, 3]) < 1.2  # the car moves forward by about 0.7 m


@pytest.mark.skipif(not KITTI.is_dir(), reason="KITTI sample data absent")
def test_known_motions_of_a_real_kitti_scan_are_recovered():
    cloud = torch.from_numpy(_kitti(0, 1.0)).float()
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate(MOTIONS)]
    sources = torch.stack([se3.transform_points(se3.inverse(p).float(), cloud) for p in truths])
    params = IcpParams(solver="torch", iterations=30, max_distance=3.0)
    result = icp(sources, cloud.expand(len(truths), -1, -1), config=params)
    for T, truth in zip(result.transform, truths, strict=True):
        dt, dr = _errors(T, truth)
        assert dt < 1e-4 and dr < 1e-3, (dt, dr)


def _fd_setup():
    """A small float64 scene for finite differences: 16 x 64 organised scans and a moved source."""
    proj = SphericalProjection.uniform(16, 10.0, -30.0, 64)
    target = raycast(torch.eye(4, dtype=torch.float64), proj).reshape(-1, 3)
    truth = random_pose(0.05, 0.1, 7)
    source = se3.transform_points(se3.inverse(truth), target)
    source = source + 0.01 * torch.randn(source.shape, generator=torch.Generator().manual_seed(3), dtype=source.dtype)
    weights = torch.rand(len(source), generator=torch.Generator().manual_seed(4), dtype=source.dtype) * 0.5 + 0.5
    return source[None], target[None], weights[None]


@pytest.mark.parametrize("backward,iterations", [("unroll", 5), ("implicit", 40)])
def test_gradients_match_finite_differences_with_frozen_correspondences(backward, iterations, monkeypatch):
    source, target, weights = _fd_setup()
    params = IcpParams(solver="torch", iterations=iterations, backward=backward, max_distance=2.0)
    probe = torch.randn(4, 4, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    seen = []
    original = association_module.NearestNeighbourIndex.associate

    def recording(self, query):
        idx, found = original(self, query)
        seen.append((idx.clone(), found.clone()))
        return idx, found

    monkeypatch.setattr(association_module.NearestNeighbourIndex, "associate", recording)

    def f(src, w):
        return (icp(src, target, w, config=params).transform * probe).sum()

    src = source.clone().requires_grad_(True)
    w = weights.clone().requires_grad_(True)
    f(src, w).backward()
    base = list(seen)
    g = torch.Generator().manual_seed(6)
    for grad, x, other in ((src.grad, source, "points"), (w.grad, weights, "weights")):
        v = torch.randn(x.shape, generator=g, dtype=x.dtype)
        eps = 1e-6
        with torch.no_grad():
            seen.clear()
            plus = f(source + eps * v, weights) if other == "points" else f(source, weights + eps * v)
            frozen = all(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]) for a, b in zip(seen, base, strict=True))
            minus = f(source - eps * v, weights) if other == "points" else f(source, weights - eps * v)
        assert frozen, "the perturbation changed a correspondence"
        fd = float((plus - minus) / (2 * eps))
        analytic = float((grad * v).sum())
        assert abs(fd - analytic) <= 1e-4 * max(1.0, abs(fd)), (other, fd, analytic)


def test_implicit_memory_graph_does_not_grow_with_iterations():
    """The implicit mode's graph is one Gauss-Newton step: the saved tensors do not depend on iterations."""
    source, target, weights = _fd_setup()
    sizes = {}
    for iterations in (3, 12):
        saved: list[int] = []

        def pack(t, saved=saved):
            saved.append(t.numel())
            return t

        src = source.clone().requires_grad_(True)
        with torch.autograd.graph.saved_tensors_hooks(pack, lambda t: t):
            icp(src, target, weights, config=IcpParams(solver="torch", iterations=iterations, backward="implicit"))
        sizes[iterations] = sum(saved)
    assert sizes[3] == sizes[12]


def test_projective_index_matches_the_projection():
    points = raycast(random_pose(0.1, 0.3, 1), PROJ).reshape(1, -1, 3).float()
    points = torch.cat((points, torch.tensor([[[0.0, 0.0, 5.0], [3.0, 0.0, -30.0]]])), dim=1)  # outside the beams
    index = ProjectiveIndex(torch.ones(1, PROJ.height * PROJ.width, dtype=torch.bool), PROJ)
    idx, found = index.associate(points)
    row, col, _ = PROJ.project(points)
    assert torch.equal(found, row >= 0)
    assert torch.equal(idx[found], (row * PROJ.width + col)[found])


def test_normals_are_unit_and_perpendicular_to_planes():
    scan = raycast(torch.eye(4, dtype=torch.float64), PROJ)
    valid = scan.abs().sum(-1) > 0
    n, ok = range_image_normals(scan, valid)
    ground = (scan[..., 2] + 1.7).abs() < 1e-6
    interior = ok & ground & torch.roll(ground, -1, -1) & torch.cat((ground[1:], ground[-2:-1]))
    assert interior.sum() > 100
    assert torch.allclose(n[interior][:, 2].abs(), torch.ones(int(interior.sum()), dtype=n.dtype), atol=1e-6)
    flat = scan.reshape(1, -1, 3)
    pn, pok = pca_normals(flat, valid.reshape(1, -1), 10)
    assert torch.allclose(pn[pok].norm(dim=-1), torch.ones(int(pok.sum()), dtype=pn.dtype))
    assert (pn[0][pok[0] & ground.reshape(-1)][:, 2].abs() > 0.99).float().mean() > 0.9


def test_organise_keeps_the_nearest_return_per_pixel():
    points = torch.tensor([[10.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 4.0, 0.0]])
    image = organise(points, SphericalProjection.uniform(3, 1.0, -1.0, 8))
    kept = image[image.abs().sum(-1) > 0]
    assert kept.shape == (2, 3) and {tuple(p) for p in kept.tolist()} == {(5.0, 0.0, 0.0), (0.0, 4.0, 0.0)}
