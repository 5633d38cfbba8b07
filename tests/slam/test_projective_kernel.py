"""The compiled soft-LM iterations of projective / pixel-window ICP (`projective_kernel`) against the torch
solver's: the same problem, so the same poses, iteration counts and gradients up to rounding."""

import pytest
import torch
from helpers.room import random_pose, raycast

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.slam import icp

PROJ = SphericalProjection.uniform(16, 10.0, -30.0, 64)
MOTIONS = [(0.02, 0.1), (0.04, 0.25), (0.01, 0.4)]



def _pairs(dtype=torch.float64):
    """Three (source, target, source weights, target weights) room pairs with holes and soft weights."""
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ)
    sources = torch.stack([raycast(random_pose(a, t, seed), PROJ) for seed, (a, t) in enumerate(MOTIONS)])
    g = torch.Generator().manual_seed(3)
    holes = torch.rand(sources.shape[:-1], generator=g, dtype=torch.float64) > 0.15
    sources = sources * holes[..., None]
    targets = target.expand(len(MOTIONS), -1, -1, -1).clone()
    sw = torch.rand(sources.shape[:-1], generator=g, dtype=torch.float64) * 0.8 + 0.2
    tw = torch.rand(targets.shape[:-1], generator=g, dtype=torch.float64) * 0.8 + 0.2
    sw[:, :2] = 0.0  # whole rows of zero weight: points the kernel skips
    return tuple(x.to(dtype) for x in (sources, targets, sw, tw))


def _params(solver: str, window: int, **extra) -> IcpParams:
    return IcpParams(solver=solver, backward="implicit", association="projective", window=window,
                     max_distance=1.0, organised_normals="window", **extra)


@pytest.mark.parametrize("window", [1, 3])
def test_compiled_iterations_land_on_the_torch_iterations_pose(window):
    src, tgt, sw, tw = _pairs()
    torch_result = icp(src, tgt, sw, tw, config=_params("torch", window), projection=PROJ)
    compiled = icp(src, tgt, sw, tw, config=_params("compiled", window), projection=PROJ)
    assert compiled.iterations == torch_result.iterations == 10
    assert torch.allclose(compiled.transform, torch_result.transform, atol=1e-9)
    assert torch.allclose(compiled.error, torch_result.error, rtol=1e-6, atol=1e-12)
    assert torch.allclose(compiled.correspondences, torch_result.correspondences, rtol=1e-9)


def test_compiled_iterations_in_float32_agree_to_float32_rounding():
    src, tgt, sw, tw = _pairs(torch.float32)
    a = icp(src, tgt, sw, tw, config=_params("torch", 3), projection=PROJ).transform
    b = icp(src, tgt, sw, tw, config=_params("compiled", 3), projection=PROJ).transform
    assert b.dtype == torch.float32
    assert torch.allclose(a, b, atol=2e-5)


def test_compiled_iterations_stop_at_the_same_tolerance():
    src, tgt, sw, tw = _pairs()
    counts = [icp(src, tgt, sw, tw, config=_params(solver, 3, iterations=40, tolerance=1e-4),
                  projection=PROJ).iterations for solver in ("torch", "compiled")]
    assert counts[0] == counts[1] < 40


def test_each_pair_of_a_compiled_batch_is_registered_as_if_alone():
    src, tgt, sw, tw = _pairs()
    batch = icp(src, tgt, sw, tw, config=_params("compiled", 3), projection=PROJ).transform
    for k in range(len(MOTIONS)):
        alone = icp(src[k:k + 1], tgt[k:k + 1], sw[k:k + 1], tw[k:k + 1], config=_params("compiled", 3),
                    projection=PROJ).transform[0]
        assert torch.equal(alone, batch[k])


def test_compiled_iterations_give_the_torch_solvers_gradients():
    src, tgt, sw, tw = _pairs()
    probe = torch.randn(len(MOTIONS), 4, 4, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    grads = []
    for solver in ("torch", "compiled"):
        leaves = [x.clone().requires_grad_(True) for x in (src, tgt, sw, tw)]
        (icp(*leaves, config=_params(solver, 3), projection=PROJ).transform * probe).sum().backward()
        grads.append(torch.cat([leaf.grad.flatten() for leaf in leaves]))
    cosine = torch.nn.functional.cosine_similarity(grads[0], grads[1], dim=0)
    assert cosine > 0.999999 and torch.allclose(grads[0].norm(), grads[1].norm(), rtol=1e-6)


def _floor(height_m: float = 1.7) -> torch.Tensor:
    """(H, W, 3) organised scan of a flat floor `height_m` below the sensor (no return above the horizon)."""
    el = torch.deg2rad(torch.tensor(PROJ.elevation_deg, dtype=torch.float64))[:, None]
    az = torch.pi * (1 - 2 * (torch.arange(PROJ.width, dtype=torch.float64) + 0.5) / PROJ.width)[None]
    down = el < -0.05
    r = torch.where(down, height_m / torch.sin(-el).clamp_min(1e-3), torch.zeros_like(el))
    pts = torch.stack((r * torch.cos(el) * torch.cos(az), r * torch.cos(el) * torch.sin(az),
                       torch.where(down, torch.full_like(r, -height_m), torch.zeros_like(r)).expand_as(r * az)), -1)
    return pts * down[..., None]


@pytest.mark.parametrize("solver", ["compiled", "torch"])
def test_a_floor_warns_degenerate_on_both_solvers(solver):
    floor = _floor()[None]
    src = (floor + torch.tensor([0.0, 0.0, 0.03], dtype=torch.float64) * (floor.abs().sum(-1, keepdim=True) > 0))
    src = src.clone().requires_grad_(True)
    with pytest.warns(RuntimeWarning, match="degenerate"):
        result = icp(src, floor, config=_params(solver, 3), projection=PROJ)
    result.transform.sum().backward()
    assert torch.isfinite(result.transform).all() and torch.isfinite(src.grad).all()
    assert abs(float(result.transform[0, 2, 3].detach()) + 0.03) < 1e-3


@pytest.mark.parametrize("solver", ["compiled", "torch"])
def test_zero_weights_warn_too_few_and_leave_the_identity_on_both_solvers(solver):
    src, tgt, _, tw = _pairs()
    w = torch.zeros(src.shape[:-1], dtype=torch.float64, requires_grad=True)
    with pytest.warns(RuntimeWarning, match="fewer than 6"):
        result = icp(src, tgt, w, tw, config=_params(solver, 3), projection=PROJ)
    result.transform.sum().backward()
    assert torch.equal(result.transform, torch.eye(4, dtype=torch.float64).expand(len(MOTIONS), 4, 4))
    assert torch.isfinite(w.grad).all()
