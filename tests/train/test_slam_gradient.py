"""Joining the SLAM gradient to the model gradient: the cap, the balance, exactness at gamma = 0."""

from __future__ import annotations

import math

import pytest
import torch

from diffslam.train.slam_gradient import combine, separate_gradients, slam_scale


def _norm(grads):
    return math.sqrt(sum(float(g.pow(2).sum()) for g in grads))


def _grads():
    w = torch.tensor([1.0, -2.0, 0.5], requires_grad=True)
    b = torch.tensor([0.3], requires_grad=True)
    model_loss = (w.sum() - 1.0) ** 2  # b unused by the model term: its gradient is zero, not None
    slam_loss = 300.0 * ((w * b).pow(2).sum() + b.pow(2).sum())
    return separate_gradients(model_loss, slam_loss, [w, b])


def test_separate_gradients_match_each_term():
    g_model, g_slam = _grads()
    assert torch.allclose(g_model[0], torch.full((3,), 2 * (-0.5 - 1.0))) and torch.equal(g_model[1], torch.zeros(1))
    assert float(g_slam[1]) == pytest.approx(300.0 * 2 * 0.3 * (1 + 4 + 0.25 + 1))


def test_cap_bounds_the_slam_part_and_leaves_small_gradients_alone():
    g_model, g_slam = _grads()
    raw = _norm(g_slam) / _norm(g_model)
    scale, stats = slam_scale(g_model, g_slam, 1.0, "cap", 0.5)
    assert stats["slam_grad_ratio"] == pytest.approx(raw) and raw > 100
    assert _norm([scale * g for g in g_slam]) == pytest.approx(0.5 * _norm(g_model))
    assert stats["slam_grad_scale"] == pytest.approx(0.5 / raw)
    tiny = 0.1 / raw  # gamma small enough that gamma |g_slam| < 0.5 |g_model|: no cap
    assert slam_scale(g_model, g_slam, tiny, "cap", 0.5)[0] == pytest.approx(tiny)


def test_balance_fixes_the_norm_ratio_and_gamma_zero_is_exact():
    g_model, g_slam = _grads()
    scale, _ = slam_scale(g_model, g_slam, 0.2, "balance", 1.0)
    assert _norm([scale * g for g in g_slam]) == pytest.approx(0.2 * _norm(g_model))
    for mode in ("cap", "balance"):
        zero, stats = slam_scale(g_model, g_slam, 0.0, mode, 1.0)
        assert zero == 0.0 and math.isnan(stats["slam_grad_scale"])
        assert all(torch.equal(a, b) for a, b in zip(combine(g_model, g_slam, zero), g_model, strict=True))
    broken = [g * float("nan") for g in g_slam]
    assert slam_scale(g_model, broken, 1.0, "cap", 1.0)[0] == 0.0
    assert all(torch.equal(a, b) for a, b in zip(combine(g_model, broken, 0.0), g_model, strict=True))
    with pytest.raises(ValueError, match="sum"):
        slam_scale(g_model, g_slam, 1.0, "sum", 1.0)
