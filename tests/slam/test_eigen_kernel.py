"""The compiled normal of 3 x 3 covariances and its Jacobian (`eigen_kernel`) against the batched torch formulas
that other devices run (`normals.smallest_eigenvector`, `normals._eigenvector_jacobian`): the same values up to
rounding on well-conditioned, planar, linear, isotropic, zero and non-finite covariances."""

import math

import pytest
import torch

from diffslam.slam.eigen_kernel import normals_and_jacobians
from diffslam.slam.normals import _eigenvector_jacobian, _normal_of_covariance, smallest_eigenvector


def _covariances() -> torch.Tensor:
    """(N, 3, 3) float64: random point sets' covariances, flat patches, lines, a sphere's and zeros."""
    g = torch.Generator().manual_seed(0)
    pts = torch.randn(200, 12, 3, generator=g, dtype=torch.float64)
    pts[50:100, :, 2] *= 1e-4  # near-planar patches
    pts[100:120, :, 1:] = 0.0  # points on a line: two equal zero eigenvalues
    pts[120:130] = 0.0  # a patch of one repeated point
    centred = pts - pts.mean(1, keepdim=True)
    cov = centred.transpose(1, 2) @ centred / pts.shape[1]
    cov[130:140] = torch.eye(3, dtype=torch.float64)  # isotropic: every unit vector is an eigenvector
    rotation = torch.linalg.qr(torch.randn(3, 3, generator=g, dtype=torch.float64))[0]
    return torch.cat((cov, (rotation @ torch.diag(torch.tensor([4.0, 1.0, 1e-6], dtype=torch.float64))
                            @ rotation.T)[None]))


def test_the_kernel_gives_the_torch_formulas_normal_and_jacobian():
    cov = _covariances()
    n_kernel, jac_kernel, trace = (torch.from_numpy(a) for a in normals_and_jacobians(cov.numpy(), True))
    n_torch = smallest_eigenvector(cov)
    jac_torch = _eigenvector_jacobian(cov, n_torch, torch.diagonal(cov, dim1=-2, dim2=-1).sum(-1))
    # the same vector; where the smallest eigenvalue is repeated (the lines) it may come with the other sign
    assert torch.allclose(n_kernel[:100], n_torch[:100], atol=1e-12, rtol=0)
    assert torch.allclose((n_kernel * n_torch).sum(-1).abs()[:120], torch.ones(120, dtype=torch.float64), atol=1e-12)
    assert torch.allclose(n_kernel[120:], n_torch[120:], atol=1e-12, rtol=0)
    finite = torch.isfinite(jac_torch).flatten(1).all(1)
    assert torch.equal(finite, torch.isfinite(jac_kernel).flatten(1).all(1))
    scale = jac_torch[finite].abs().flatten(1).amax(1, keepdim=True)[..., None]
    assert torch.allclose(jac_kernel[finite] / scale, jac_torch[finite] / scale, atol=1e-9, rtol=0)
    assert torch.equal(trace, torch.diagonal(cov, dim1=-2, dim2=-1).sum(-1))
    # on the well-conditioned ones the normal is the eigenvector of the smallest eigenvalue
    _, vectors = torch.linalg.eigh(cov[:50])
    assert torch.allclose((n_kernel[:50] * vectors[..., 0]).sum(-1).abs(), torch.ones(50, dtype=torch.float64),
                          atol=1e-9)


def test_without_a_jacobian_the_kernel_leaves_it_zero_and_the_normal_unchanged():
    cov = _covariances().numpy()
    n_with, _, _ = normals_and_jacobians(cov, True)
    n_without, jac, _ = normals_and_jacobians(cov, False)
    assert (n_with == n_without).all() and not jac.any()


def test_a_non_finite_covariance_gives_an_invalid_normal_and_leaves_the_others_alone():
    cov = _covariances()[:3].clone()
    cov[1, 0, 0] = math.nan
    cov[2, 1, 2] = cov[2, 2, 1] = math.inf
    for needs_grad in (False, True):
        c = cov.clone().requires_grad_(needs_grad)
        n, ok = _normal_of_covariance(c, torch.ones(3, dtype=torch.bool))
        assert ok.tolist() == [True, False, False] and torch.isfinite(n).all()
        assert torch.allclose(n[0], smallest_eigenvector(cov[:1])[0], atol=1e-12)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_the_normals_gradient_is_the_torch_formulas(dtype):
    """The differentiable normal's vector-Jacobian product equals the one through the torch J, in each dtype."""
    cov = _covariances()[:50].to(dtype).requires_grad_()
    weights = torch.randn(50, 3, generator=torch.Generator().manual_seed(1), dtype=dtype)
    n, ok = _normal_of_covariance(cov, torch.ones(50, dtype=torch.bool))
    (grad,) = torch.autograd.grad((n * weights).sum(), cov)
    c = cov.detach().double()
    n0 = smallest_eigenvector(c)
    jac = _eigenvector_jacobian(c, n0, torch.diagonal(c, dim1=-2, dim2=-1).sum(-1)).to(dtype)
    expected = -(jac.transpose(-1, -2) @ weights[..., None]) @ n0.to(dtype)[..., None, :]
    tolerance = 1e-10 if dtype == torch.float64 else 1e-4
    assert ok.all() and torch.allclose(grad, expected, atol=tolerance * float(expected.abs().max()), rtol=0)
