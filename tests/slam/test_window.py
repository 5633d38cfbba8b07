"""The windowed projective association and the window-PCA normals of organised scans: equal to brute force,
known motions recovered, gradients exact for the association (finite differences with frozen pairs)."""

import math

import pytest
import torch
from helpers.room import random_pose, raycast

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.slam import association as association_module
from diffslam.slam import icp, se3
from diffslam.slam.association import ProjectiveIndex, WindowIndex
from diffslam.slam.normals import smallest_eigenvector, window_normals

PROJ = SphericalProjection.uniform(16, 10.0, -30.0, 64)



def _scan_with_holes(seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    scan = raycast(random_pose(0.05, 0.2, seed), PROJ)
    valid = torch.rand(scan.shape[:2], generator=torch.Generator().manual_seed(seed)) > 0.2
    return scan * valid[..., None], valid


def test_window_index_is_the_nearest_valid_pixel_of_the_window():
    target, valid = _scan_with_holes(0)
    query = raycast(random_pose(0.08, 0.4, 1), PROJ).reshape(1, -1, 3)
    flat, fvalid = target.reshape(1, -1, 3), valid.reshape(1, -1)
    k, max_distance = 3, 0.6
    idx, found = WindowIndex(flat, fvalid, PROJ, k, max_distance).associate(query)
    row, col, inside = ProjectiveIndex(fvalid, PROJ).pixels(query)
    H, W = PROJ.height, PROJ.width
    for n in range(query.shape[1]):
        best, arg = math.inf, -1
        if inside[0, n]:
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    r, c = int(row[0, n]) + dr, (int(col[0, n]) + dc) % W
                    if 0 <= r < H and valid[r, c]:
                        d = float((target[r, c] - query[0, n]).norm())
                        if d < best:
                            best, arg = d, r * W + c
        assert bool(found[0, n]) == (best < max_distance)
        if best < max_distance:
            assert int(idx[0, n]) == arg


def test_window_index_of_a_batch_is_each_pair_alone():
    pairs = [(_scan_with_holes(seed), raycast(random_pose(0.06, 0.3, seed + 10), PROJ).reshape(1, -1, 3))
             for seed in (5, 6)]
    alone = [WindowIndex(t.reshape(1, -1, 3), v.reshape(1, -1), PROJ, 3, 0.6).associate(q) for (t, v), q in pairs]
    target = torch.cat([t.reshape(1, -1, 3) for (t, _), _ in pairs])
    valid = torch.cat([v.reshape(1, -1) for (_, v), _ in pairs])
    idx, found = WindowIndex(target, valid, PROJ, 3, 0.6).associate(torch.cat([q for _, q in pairs]))
    assert found.any()
    for b, (i, f) in enumerate(alone):
        assert torch.equal(found[b:b + 1], f) and torch.equal(idx[b:b + 1], i)


def test_window_one_is_the_projective_pixel():
    target, valid = _scan_with_holes(2)
    query = raycast(random_pose(0.02, 0.1, 3), PROJ).reshape(1, -1, 3)
    flat, fvalid = target.reshape(1, -1, 3), valid.reshape(1, -1)
    idx, found = WindowIndex(flat, fvalid, PROJ, 1, 1e6).associate(query)
    pidx, pfound = ProjectiveIndex(fvalid, PROJ).associate(query)
    assert torch.equal(found, pfound) and torch.equal(idx[found], pidx[pfound])


def test_window_normals_equal_the_pca_of_the_window():
    scan, valid = _scan_with_holes(4)
    n, ok = window_normals(scan.float(), valid, 5)
    H, W = valid.shape
    g = torch.Generator().manual_seed(0)
    for r, c in (divmod(int(i), W) for i in torch.randint(0, H * W, (60,), generator=g)):
        pts = [scan[rr, cc % W] for rr in range(r - 2, r + 3) for cc in range(c - 2, c + 3)
               if 0 <= rr < H and valid[rr, cc % W]]
        if not valid[r, c] or len(pts) < 3:
            assert not ok[r, c]
            continue
        p = torch.stack(pts)
        centred = p - p.mean(0)
        expected = smallest_eigenvector(centred.T @ centred / len(p))
        assert ok[r, c]
        assert abs(abs(float(n[r, c].double() @ expected)) - 1) < 1e-4, (r, c)


def test_window_normals_without_a_gradient_are_the_differentiable_ones():
    """Fixed points (no gradient to take) skip the eigenvector's Jacobian: same normals, same validity."""
    scan, valid = _scan_with_holes(7)
    fixed, fixed_ok = window_normals(scan.float(), valid, 5)
    moving = scan.float().requires_grad_(True)
    n, ok = window_normals(moving, valid, 5)
    assert fixed.grad_fn is None and n.grad_fn is not None
    assert torch.equal(fixed_ok, ok) and torch.equal(fixed, n.detach())
    with torch.no_grad():
        assert torch.equal(window_normals(moving, valid, 5)[0], fixed)


def test_window_normals_are_perpendicular_to_the_floor_far_away():
    """float32 points 30-40 m out: the float64 moments keep the floor's normal vertical."""
    proj = SphericalProjection.uniform(8, -2.4, -3.3, 256)
    d = proj.ray_directions(torch.zeros(1, dtype=torch.float64))
    scan = (d * (-1.7 / d[..., 2:3])).float()  # the plane z = -1.7 at 30-40 m
    n, ok = window_normals(scan, torch.ones(scan.shape[:2], dtype=torch.bool), 5)
    assert ok.all() and (n[..., 2].abs() > 0.9999).all()


MOTIONS = [(0.05, 0.02), (0.1, 0.2), (0.2, 0.5), (0.3, 1.0)]


@pytest.mark.parametrize("window", [3, 5])
def test_windowed_icp_recovers_known_motions(window):
    proj = SphericalProjection.uniform(32, 10.0, -30.0, 256)
    target = raycast(torch.eye(4, dtype=torch.float64), proj)
    truths = [random_pose(a, t, seed) for seed, (a, t) in enumerate(MOTIONS)]
    sources = torch.stack([raycast(p, proj) for p in truths]).float()
    params = IcpParams(iterations=30, max_distance=3.0, association="projective", window=window,
                       organised_normals="window")
    result = icp(sources, target.float().expand(len(truths), -1, -1, -1), config=params, projection=proj)
    for T, truth in zip(result.transform, truths, strict=True):
        E = se3.inverse(truth.float()) @ T
        dt, dr = float(E[:3, 3].norm()), math.degrees(float(se3.so3_log(E[:3, :3]).norm()))
        assert dt < 0.02 and dr < 0.15, (dt, dr)


@pytest.mark.parametrize("backward,iterations", [("unroll", 4), ("implicit", 30)])
def test_windowed_gradients_match_finite_differences_with_frozen_correspondences(backward, iterations,
                                                                                 monkeypatch):
    """Exact gradients for the windowed association, through the window-PCA normals of both scans."""
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ)[None]
    source = raycast(random_pose(0.03, 0.15, 7), PROJ)[None]
    weights = torch.rand(source.shape[:-1], generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    weights = weights * 0.5 + 0.5
    params = IcpParams(iterations=iterations, backward=backward, max_distance=2.0, association="projective",
                       window=3, organised_normals="window")
    probe = torch.randn(4, 4, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    seen = []
    original = WindowIndex.associate

    def recording(self, query):
        idx, found = original(self, query)
        seen.append((idx.clone(), found.clone()))
        return idx, found

    monkeypatch.setattr(association_module.WindowIndex, "associate", recording)

    def f(src, tgt, w):
        return (icp(src, tgt, w, config=params, projection=PROJ).transform * probe).sum()

    src = source.clone().requires_grad_(True)
    tgt = target.clone().requires_grad_(True)
    w = weights.clone().requires_grad_(True)
    f(src, tgt, w).backward()
    base = list(seen)
    g = torch.Generator().manual_seed(6)
    for grad, which in ((src.grad, 0), (tgt.grad, 1), (w.grad, 2)):
        x = (source, target, weights)[which]
        v = torch.randn(x.shape, generator=g, dtype=x.dtype) * (x.abs().sum(-1, keepdim=True) > 0 if which < 2
                                                               else 1)
        eps = 1e-6

        def at(sign, which=which, v=v, eps=eps):
            args = [source, target, weights]
            args[which] = args[which] + sign * eps * v
            return f(*args)

        with torch.no_grad():
            seen.clear()
            plus = at(1)
            frozen = all(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]) for a, b in zip(seen, base, strict=True))
            minus = at(-1)
        assert frozen, "the perturbation changed a correspondence"
        fd = float((plus - minus) / (2 * eps))
        analytic = float((grad * v).sum())
        assert abs(fd - analytic) <= 1e-4 * max(1.0, abs(fd)), (which, fd, analytic)


@pytest.mark.parametrize("kind", ["window", "pca"])
def test_normal_gradients_match_finite_differences(kind):
    """The eigenvector's exact first-order gradient (not a power-step approximation), both normal kinds."""
    from diffslam.slam.normals import pca_normals

    scan = raycast(random_pose(0.05, 0.2, 3), PROJ)
    scan = scan + 0.01 * torch.randn(scan.shape, generator=torch.Generator().manual_seed(0), dtype=scan.dtype)
    valid = torch.ones(scan.shape[:2], dtype=torch.bool)
    probe = torch.randn(scan.shape, generator=torch.Generator().manual_seed(1), dtype=scan.dtype)

    def f(x):
        if kind == "window":
            n, ok = window_normals(x, valid, 3)
        else:
            n, ok = pca_normals(x.reshape(1, -1, 3), valid.reshape(1, -1), 8)
            n, ok = n.reshape(x.shape), ok.reshape(valid.shape)
        return ((n * probe).sum(-1).square() * ok).sum()  # normals have arbitrary sign

    x = scan.clone().requires_grad_(True)
    f(x).backward()
    v = torch.randn(scan.shape, generator=torch.Generator().manual_seed(2), dtype=scan.dtype)
    eps = 1e-7  # the k-nearest-neighbour sets of the room scan change within 1e-6
    with torch.no_grad():
        fd = float((f(scan + eps * v) - f(scan - eps * v)) / (2 * eps))
    analytic = float((x.grad * v).sum())
    assert abs(fd - analytic) <= 1e-5 * max(1.0, abs(fd)), (fd, analytic)


def test_implicit_graph_of_windowed_icp_does_not_grow_with_iterations():
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ)[None].float()
    source = raycast(random_pose(0.03, 0.15, 7), PROJ)[None].float()
    sizes = {}
    for iterations in (3, 12):
        saved: list[int] = []

        def pack(t, saved=saved):
            saved.append(t.numel())
            return t

        src = source.clone().requires_grad_(True)
        params = IcpParams(iterations=iterations, backward="implicit", association="projective", window=3)
        with torch.autograd.graph.saved_tensors_hooks(pack, lambda t: t):
            icp(src, target, config=params, projection=PROJ)
        sizes[iterations] = sum(saved)
    assert sizes[3] == sizes[12] > 0


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_windowed_icp_on_cuda_matches_cpu():
    """The same torch code on both devices: the windowed association and window normals agree."""
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ)[None]
    source = raycast(random_pose(0.05, 0.3, 9), PROJ)[None]
    params = IcpParams(iterations=15, association="projective", window=3, organised_normals="window")
    cpu = icp(source, target, config=params, projection=PROJ).transform
    gpu = icp(source.cuda(), target.cuda(), config=params, projection=PROJ).transform.cpu()
    assert torch.allclose(cpu, gpu, atol=1e-8)
