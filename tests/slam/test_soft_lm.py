"""The soft LM's one schedule (`soft_lm`) drives both of its iterations: on the same problems the torch
iteration and the compiled kernel give every iterate the same damping and the same step gate (to float64
rounding) and the same decision (damping grown or shrunk; the stopping rule: test_projective_kernel.py); the
kernel's cache is dropped when the schedule's source changes."""

import pytest
import torch
from helpers.room import random_pose, raycast

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.slam.icp import _soft_lm
from diffslam.slam.soft_lm import SoftLm, converged, damping_floor, soft_factors

PROJ = SphericalProjection.uniform(16, 10.0, -30.0, 64)
MOTIONS = [(0.02, 0.1), (0.04, 0.25), (0.01, 0.4), (0.08, 0.6)]


def _problem():
    """Four room pairs (one far apart), with holes and soft weights, float64."""
    target = raycast(torch.eye(4, dtype=torch.float64), PROJ)
    sources = torch.stack([raycast(random_pose(a, t, seed), PROJ) for seed, (a, t) in enumerate(MOTIONS)])
    g = torch.Generator().manual_seed(7)
    sources = sources * (torch.rand(sources.shape[:-1], generator=g, dtype=torch.float64) > 0.1)[..., None]
    targets = target.expand(len(MOTIONS), -1, -1, -1).clone()
    sw = torch.rand(sources.shape[:-1], generator=g, dtype=torch.float64) * 0.8 + 0.2
    tw = torch.rand(targets.shape[:-1], generator=g, dtype=torch.float64) * 0.8 + 0.2
    return sources, targets, sw, tw


SCHEDULES = {
    "defaults": {},
    "sharp damping gate": {"sigma": 1e3, "initial_damping": 1e-2},
    "accept gate": {"gate": "accept", "step_sharpness": 1e3, "sigma": 300.0, "lambda_min": 0.3, "lambda_max": 3.0},
    "D and nu": {"initial_damping": 1e-3, "D": 0.5, "sigma": 200.0, "nu": 20.0},
}


def _trace(params: IcpParams, solver: str):
    trace: list = []
    with torch.no_grad():
        _soft_lm(*_problem(), None, params, PROJ, solver, trace)
    damping = torch.stack([d for d, _ in trace])
    step = torch.stack([s for _, s in trace])
    return damping, step


@pytest.mark.parametrize(("name", "window"), [("defaults", 3), ("sharp damping gate", 1), ("accept gate", 1),
                                              ("accept gate", 3), ("D and nu", 1)])
def test_torch_and_compiled_iterates_take_the_same_damping_and_step(name, window):
    params = IcpParams(solver="compiled", backward="implicit", association="projective", window=window,
                       iterations=8, organised_normals="window", **SCHEDULES[name])
    d_torch, s_torch = _trace(params, "soft_lm_torch")
    d_kernel, s_kernel = _trace(params, "soft_lm_kernel")
    assert d_torch.shape == d_kernel.shape == (8, len(MOTIONS))
    assert torch.allclose(d_kernel, d_torch, rtol=1e-9, atol=0.0)
    assert torch.allclose(s_kernel, s_torch, rtol=0.0, atol=1e-9)
    before = torch.cat((torch.full((1, len(MOTIONS)), params.initial_damping, dtype=torch.float64), d_torch[:-1]))
    grew_torch = d_torch > before
    grew_kernel = d_kernel > torch.cat((before[:1], d_kernel[:-1]))
    assert torch.equal(grew_torch, grew_kernel)
    if name != "defaults":  # these schedules decide: some iterates shrink the damping, some grow it
        assert grew_torch.any() and not grew_torch.all(), grew_torch


def test_the_schedule_is_read_from_the_params_once():
    lm = SoftLm.of(IcpParams(gate="accept", initial_damping=0.5, nu=3.0))
    assert lm == SoftLm(0.5, 0.5, 2.0, 1.0, 1.0, False, 1.0, 3.0)
    assert SoftLm.of(IcpParams()).paper_gate


def test_the_formulas_work_on_tensors_and_scalars_alike():
    """The same function on tensors (torch's arithmetic) and on floats (math's): equal values, and eq. 4's
    limits (the factor tends to lambda_max as the look-ahead worsens, to lambda_min as it improves)."""
    import math

    lm = SoftLm.of(IcpParams(sigma=10.0, step_sharpness=10.0, gate="accept"))
    diffs = [-100.0, -0.05, 0.0, 0.05, 100.0]
    factor_t, step_t = soft_factors(lm, torch.zeros(5, dtype=torch.float64), torch.tensor(diffs, dtype=torch.float64),
                                    torch.exp, torch.sigmoid, torch.clamp)
    for k, diff in enumerate(diffs):
        factor, step = soft_factors(lm, 0.0, diff, math.exp, lambda x: 1.0 / (1.0 + math.exp(-x)),
                                    lambda x, lo, hi: min(max(x, lo), hi))
        assert math.isclose(factor, float(factor_t[k]), rel_tol=1e-14)
        assert math.isclose(step, float(step_t[k]), rel_tol=1e-14)
    assert math.isclose(float(factor_t[-1]), 2.0) and math.isclose(float(factor_t[0]), 0.5)
    assert float(step_t[0]) == 1.0 and float(step_t[-1]) < 1e-300
    assert damping_floor(6.0, 6.0) == 1e-6 + 1e-12 and damping_floor(0.0, 1) == 1e-12
    assert converged(1e-4, 1e-3) and not converged(1e-4, 0.0) and not converged(1e-2, 1e-3)


def test_the_kernels_cache_is_dropped_when_the_schedule_changes(tmp_path):
    from diffslam.slam.projective_kernel import drop_stale_cache

    source = tmp_path / "soft_lm.py"
    source.write_text("A = 1\n")
    index = tmp_path / "projective_kernel.soft_lm-200.py311.nbi"
    other = tmp_path / "eigen_kernel.normals-84.py311.nbi"
    index.write_text("x")
    other.write_text("x")
    assert drop_stale_cache(tmp_path, source, "projective_kernel")  # no digest yet: dropped
    assert not index.exists() and other.exists()
    index.write_text("x")
    assert not drop_stale_cache(tmp_path, source, "projective_kernel") and index.exists()  # unchanged: kept
    source.write_text("A = 2\n")
    assert drop_stale_cache(tmp_path, source, "projective_kernel") and not index.exists()
