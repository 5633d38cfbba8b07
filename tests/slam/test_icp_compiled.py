"""The 'compiled' ICP solver's Open3D path: Open3D's registration with the implicit-function-theorem
gradient. Agreement with the torch soft LM's implicit mode on real KITTI pairs (poses, gradient cosines),
gradients against finite differences with the library's correspondences held fixed (float64), batches, a
given initial pose, organised scans, which solver each configuration runs, and CUDA tensors where present."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers.room import random_pose, raycast

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.slam import icp, se3
from diffslam.slam import icp_compiled as compiled_module
from diffslam.slam.icp import select_solver

KITTI = Path(__file__).resolve().parents[3] / "shared" / "data" / "kitti-velodyne-sample"



def _errors(T: torch.Tensor, truth: torch.Tensor) -> tuple[float, float]:
    E = se3.inverse(truth.to(T.dtype)) @ T
    return float(E[:3, 3].norm()), math.degrees(float(se3.so3_log(E[:3, :3]).norm()))


def _kitti(index: int, voxel: float) -> torch.Tensor:
    o3d = pytest.importorskip("open3d")
    points = np.fromfile(KITTI / f"{index:06d}.bin", dtype=np.float32).reshape(-1, 4)[:, :3]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    return torch.from_numpy(np.asarray(cloud.voxel_down_sample(voxel).points))


def _grads(source, target, weights, params, probe):
    s, t = source.clone().requires_grad_(True), target.clone().requires_grad_(True)
    w = weights.clone().requires_grad_(True)
    result = icp(s, t, w, config=params)
    (result.transform * probe).sum().backward()
    return result.transform.detach(), (s.grad, t.grad, w.grad)


@pytest.mark.skipif(not KITTI.is_dir(), reason="KITTI sample data absent")
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_kitti_pairs_match_the_torch_soft_lms_implicit_mode(dtype):
    """Both solvers converge to the same pose on real pairs; the gradients to source points, target points
    (through their normals) and weights point the same way (the torch mode's last step is damped by
    initial_damping, 1e-4, so they differ by about that much)."""
    pairs = [(_kitti(1, 1.0), _kitti(0, 1.0)), (_kitti(3, 1.0), _kitti(2, 1.0))]
    probe = torch.randn(4, 4, generator=torch.Generator().manual_seed(1), dtype=dtype)
    for src, tgt in pairs:
        source, target = src.to(dtype)[None], tgt.to(dtype)[None]
        weights = torch.ones(source.shape[:-1], dtype=dtype)
        T_lib, g_lib = _grads(source, target, weights, IcpParams(iterations=20), probe)
        T_torch, g_torch = _grads(source, target, weights, IcpParams(iterations=20, solver="torch"), probe)
        dt, dr = _errors(T_lib[0].double(), T_torch[0].double())
        assert dt < 1e-3 and dr < 0.01, (dt, dr)
        for a, b in zip(g_lib, g_torch, strict=True):
            cosine = float(torch.nn.functional.cosine_similarity(a.flatten().double(), b.flatten().double(), dim=0))
            assert cosine >= 0.999, cosine
            assert 0.98 < float(a.norm() / b.norm()) < 1.02


def _fd_scene(organised: bool):
    """A float64 room scan (16 x 64 beams) and a moved, noisy copy, 1 cm jitter on both (so that no point has
    tied nearest neighbours), soft weights on both."""
    proj = SphericalProjection.uniform(16, 10.0, -30.0, 64)
    g = torch.Generator().manual_seed(3)
    target = raycast(torch.eye(4, dtype=torch.float64), proj)
    source = se3.transform_points(se3.inverse(random_pose(0.05, 0.1, 7)), target)
    target = target + 0.01 * torch.randn(target.shape, generator=g, dtype=target.dtype)
    source = source + 0.01 * torch.randn(source.shape, generator=g, dtype=source.dtype)
    if not organised:
        source, target = source.reshape(-1, 3), target.reshape(-1, 3)
    sw = torch.rand(source.shape[:-1], generator=g, dtype=source.dtype) * 0.5 + 0.5
    tw = torch.rand(target.shape[:-1], generator=g, dtype=target.dtype) * 0.5 + 0.5
    return source[None], target[None], sw[None], tw[None]


@pytest.mark.parametrize("organised", [False, True])
def test_gradients_match_finite_differences_with_the_correspondences_fixed(organised, monkeypatch):
    """Gradient of a probe of the transform to source points, target points, source and target weights
    against central differences (float64, eps 1e-6) of the whole forward (Open3D and the torch steps), where
    the perturbation leaves Open3D's final correspondences as they were: relative error <= 1e-3."""
    source, target, sw, tw = _fd_scene(organised)
    params = IcpParams(iterations=40, max_distance=2.0, refine_steps=3)
    probe = torch.randn(4, 4, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    seen = []
    original = compiled_module.library_solve

    def recording(*args):
        out = original(*args)
        seen.append([np.concatenate(rows) for rows in out[1:3]])
        return out

    monkeypatch.setattr(compiled_module, "library_solve", recording)

    def f(x):
        return (icp(*x, config=params).transform * probe).sum()

    inputs = [source, target, sw, tw]
    leaves = [x.clone().requires_grad_(True) for x in inputs]
    f(leaves).backward()
    base = seen[-1]
    g = torch.Generator().manual_seed(6)
    for i, name in enumerate(("source points", "target points", "source weights", "target weights")):
        v = torch.randn(inputs[i].shape, generator=g, dtype=torch.float64)
        values = []
        for sign in (1, -1):
            moved = list(inputs)
            moved[i] = inputs[i] + sign * 1e-6 * v
            with torch.no_grad():
                values.append(float(f(moved)))
            assert all(np.array_equal(a, b) for a, b in zip(seen[-1], base, strict=True)), name
        fd = (values[0] - values[1]) / 2e-6
        analytic = float((leaves[i].grad * v).sum())
        assert abs(fd - analytic) <= 1e-3 * abs(fd), (name, fd, analytic)


def test_each_pair_of_a_batch_is_registered_as_if_alone_from_its_initial_pose():
    """A batch of three pairs of different motions and sizes of weights, each from its own initial pose:
    each pair gets the transform, error, count and weight gradient of that pair registered alone, and the
    truth (the source is an exact moved copy of the target)."""
    cloud = raycast(torch.eye(4, dtype=torch.float64), SphericalProjection.uniform(16, 10.0, -30.0, 128))
    cloud = cloud.reshape(-1, 3).float()
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate([(0.05, 0.02), (0.1, 0.2), (0.4, 2.5)])]
    sources = torch.stack([se3.transform_points(se3.inverse(p).float(), cloud) for p in truths])
    targets = cloud.expand(3, -1, -1)
    weights = torch.rand(sources.shape[:-1], generator=torch.Generator().manual_seed(0)) + 0.1
    init = torch.stack([torch.eye(4), torch.eye(4), (truths[2] @ se3.from_rt(torch.eye(3, dtype=torch.float64),
                        torch.tensor([0.1, -0.1, 0.05], dtype=torch.float64))).float()])  # a start near the truth
    params = IcpParams(iterations=30, max_distance=3.0)
    w = weights.clone().requires_grad_(True)
    batch = icp(sources, targets, w, init=init, config=params)
    batch.transform.sum().backward()
    for b in range(3):
        wb = weights[b:b + 1].clone().requires_grad_(True)
        alone = icp(sources[b:b + 1], targets[:1], wb, init=init[b:b + 1], config=params)
        alone.transform.sum().backward()
        assert torch.allclose(batch.transform[b], alone.transform[0], atol=1e-5)
        assert torch.allclose(batch.error[b], alone.error[0], rtol=1e-3, atol=1e-9)
        assert torch.allclose(batch.correspondences[b], alone.correspondences[0], rtol=1e-5)
        assert torch.allclose(w.grad[b], wb.grad[0], rtol=1e-3, atol=1e-6)
        dt, dr = _errors(batch.transform[b].detach().double(), truths[b])
        assert dt < 1e-4 and dr < 1e-3, (b, dt, dr)


def test_organised_scans_register_like_the_torch_soft_lm_with_nearest_association():
    """Range images with nearest-neighbour association: Open3D is handed the torch window normals, so both
    solvers solve the same problem and agree on pose and on the gradient to the source points."""
    proj = SphericalProjection.uniform(32, 10.0, -30.0, 256)
    target = raycast(torch.eye(4, dtype=torch.float64), proj)[None]
    source = raycast(random_pose(0.05, 0.3, 2), proj)[None]
    probe = torch.randn(4, 4, generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    out = {}
    for solver in ("compiled", "torch"):
        s = source.clone().requires_grad_(True)
        params = IcpParams(iterations=20, max_distance=2.0, solver=solver, association="nearest")
        T = icp(s, target, config=params, projection=proj).transform
        (T * probe).sum().backward()
        out[solver] = (T.detach(), s.grad)
    dt, dr = _errors(out["compiled"][0][0], out["torch"][0][0])
    assert dt < 1e-3 and dr < 0.01, (dt, dr)
    a, b = out["compiled"][1].flatten(), out["torch"][1].flatten()
    assert float(torch.nn.functional.cosine_similarity(a, b, dim=0)) >= 0.999


def test_the_solver_is_chosen_by_association_and_backward():
    """'compiled' calls Open3D only with nearest association (clouds always), the soft LM's kernel with
    projective association of projected range images; the unrolled backward and 'torch' run the torch soft LM."""
    assert select_solver(IcpParams(), projected=False) == "open3d"
    assert select_solver(IcpParams(association="projective"), projected=False) == "open3d"  # clouds: nearest
    assert select_solver(IcpParams(association="projective"), projected=True) == "soft_lm_kernel"
    assert select_solver(IcpParams(association="nearest"), projected=True) == "open3d"
    assert select_solver(IcpParams(backward="unroll"), projected=False) == "soft_lm_torch"
    assert select_solver(IcpParams(association="projective", backward="unroll"), projected=True) == "soft_lm_torch"
    assert select_solver(IcpParams(solver="torch"), projected=True) == "soft_lm_torch"


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")
def test_cuda_tensors_give_the_cpu_result():
    """The library runs on CPU copies; transform and gradients come back on the input's device."""
    source, target, sw, tw = _fd_scene(organised=False)
    probe = torch.randn(4, 4, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    params = IcpParams(iterations=20, max_distance=2.0)
    T_cpu, g_cpu = _grads(source, target, sw, params, probe)
    T_gpu, g_gpu = _grads(source.cuda(), target.cuda(), sw.cuda(), params, probe.cuda())
    assert T_gpu.device.type == "cuda" and torch.allclose(T_gpu.cpu(), T_cpu, atol=1e-9)
    for a, b in zip(g_cpu, g_gpu, strict=True):
        assert b.device.type == "cuda" and torch.allclose(b.cpu(), a, rtol=1e-6, atol=1e-9)
