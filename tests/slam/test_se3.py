"""SE(3) maps: round trips near zero and near pi, agreement of closed forms, gradients (gradcheck)."""

import math

import pytest
import torch

from diffslam.slam import se3


def _twists(scale: float, dtype: torch.dtype, n: int = 64) -> torch.Tensor:
    g = torch.Generator().manual_seed(0)
    xi = torch.randn(n, 6, generator=g, dtype=torch.float64)
    xi[:, 3:] = xi[:, 3:] / xi[:, 3:].norm(dim=-1, keepdim=True) * scale
    return xi.to(dtype)


@pytest.mark.parametrize("dtype,tol", [(torch.float32, 2e-5), (torch.float64, 1e-12)])
@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-3, 0.3, 2.0, math.pi - 1e-4])
def test_log_inverts_exp(dtype, tol, angle):
    xi = _twists(angle, dtype)
    T = se3.se3_exp(xi)
    assert torch.allclose(T[:, :3, :3] @ T[:, :3, :3].transpose(-1, -2), torch.eye(3, dtype=dtype), atol=tol * 10)
    assert torch.allclose(se3.se3_log(T), xi, atol=tol * 10 * max(1.0, angle))
    assert torch.allclose(se3.so3_exp(xi[:, 3:]), T[:, :3, :3], atol=tol * 10)


def test_log_at_exactly_pi_gives_an_angle_of_pi():
    R = se3.so3_exp(torch.tensor([[0.0, 0.0, math.pi], [math.pi / math.sqrt(2), math.pi / math.sqrt(2), 0.0]],
                                 dtype=torch.float64))
    w = se3.so3_log(R)
    assert torch.allclose(w.norm(dim=-1), torch.full((2,), math.pi, dtype=torch.float64), atol=1e-6)
    assert torch.allclose(se3.so3_exp(w), R, atol=1e-6)


def test_inverse_and_compose():
    T = se3.se3_exp(_twists(0.7, torch.float64))
    eye = torch.eye(4, dtype=torch.float64).expand_as(T)
    assert torch.allclose(se3.compose(T, se3.inverse(T)), eye, atol=1e-12)
    assert torch.allclose(se3.inverse(T), torch.linalg.inv(T), atol=1e-12)
    p = torch.randn(64, 5, 3, dtype=torch.float64)
    assert torch.allclose(se3.transform_points(se3.inverse(T), se3.transform_points(T, p)), p, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-4, 0.5, math.pi - 0.05])
def test_gradcheck_exp_and_log(angle):
    xi = _twists(angle, torch.float64, n=3).requires_grad_(True)
    assert torch.autograd.gradcheck(se3.se3_exp, (xi,))
    T = se3.se3_exp(xi.detach()).requires_grad_(True)
    assert torch.autograd.gradcheck(se3.se3_log, (T,))
    w = xi.detach()[:, 3:].clone().requires_grad_(True)
    assert torch.autograd.gradcheck(se3.so3_exp, (w,))


def test_rotation_angle_sq_is_smooth_at_identity():
    R = torch.eye(3, dtype=torch.float64).repeat(2, 1, 1).requires_grad_(True)
    a = se3.rotation_angle_sq(R).sum()
    a.backward()
    assert a.item() == 0.0 and torch.isfinite(R.grad).all()
