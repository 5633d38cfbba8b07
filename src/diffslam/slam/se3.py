"""Batched SE(3) / SO(3) maps in torch: exponential, logarithm, compose, inverse.

Twists are (..., 6) vectors `[v, w]`, translation first (gradSLAM's and this package's ICP order);
transforms are (..., 4, 4) homogeneous matrices. Every function is differentiable and stays finite at a
zero rotation and at a rotation of pi (Taylor expansions where the closed forms cancel), in float32 and
float64.
"""

from __future__ import annotations

import torch


def _small_threshold(dtype: torch.dtype) -> float:
    """theta^2 below which the Taylor series replaces the closed forms (cancellation in float32)."""
    return 1e-6 if dtype == torch.float64 else 1e-2


def hat(w: torch.Tensor) -> torch.Tensor:
    """(..., 3) -> (..., 3, 3) skew-symmetric matrix with hat(w) @ x == cross(w, x)."""
    zero = torch.zeros_like(w[..., 0])
    wx, wy, wz = w.unbind(-1)
    return torch.stack(
        (
            torch.stack((zero, -wz, wy), -1),
            torch.stack((wz, zero, -wx), -1),
            torch.stack((-wy, wx, zero), -1),
        ),
        dim=-2,
    )


def vee(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) skew part -> (..., 3), the inverse of `hat` on skew-symmetric matrices."""
    return torch.stack((m[..., 2, 1], m[..., 0, 2], m[..., 1, 0]), dim=-1)


def _exp_coefficients(theta2: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """a = sin(t)/t, b = (1 - cos t)/t^2 for t^2 = theta2, stable at zero."""
    small = theta2 < _small_threshold(theta2.dtype)
    t2 = torch.where(small, torch.ones_like(theta2), theta2)
    t = torch.sqrt(t2)
    a = torch.where(small, 1 - theta2 / 6 + theta2**2 / 120, torch.sin(t) / t)
    b = torch.where(small, 0.5 - theta2 / 24 + theta2**2 / 720, 2 * torch.sin(t / 2) ** 2 / t2)
    return a, b


def so3_exp(w: torch.Tensor) -> torch.Tensor:
    """(..., 3) rotation vectors (radians) -> (..., 3, 3) rotation matrices (Rodrigues)."""
    a, b = _exp_coefficients((w * w).sum(-1))
    W = hat(w)
    eye = torch.eye(3, dtype=w.dtype, device=w.device).expand_as(W)
    return eye + a[..., None, None] * W + b[..., None, None] * (W @ W)


def twist_matrix(xi: torch.Tensor) -> torch.Tensor:
    """(..., 6) twists [v, w] -> (..., 4, 4) elements of the Lie algebra se(3)."""
    top = torch.cat((hat(xi[..., 3:]), xi[..., :3, None]), dim=-1)
    return torch.cat((top, torch.zeros_like(top[..., :1, :])), dim=-2)


def se3_exp(xi: torch.Tensor) -> torch.Tensor:
    """(..., 6) twists [v, w] -> (..., 4, 4) transforms: R = exp(w), t = V(w) v.

    torch's matrix exponential (scaling and squaring) is exact to rounding on se(3), stable at zero and
    cheaper per call than the closed form's many small operations.
    """
    return torch.linalg.matrix_exp(twist_matrix(xi))


def so3_log(R: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) rotations -> (..., 3) rotation vectors with angle in [0, pi].

    theta = atan2(|s|, c) with s the axial vector of the skew part and c = (trace - 1) / 2; near pi the
    axis comes from the symmetric part, since s vanishes there.
    """
    s = vee(R - R.transpose(-1, -2)) / 2
    sn2 = (s * s).sum(-1)
    c = ((R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]) - 1) / 2
    near_pi = (c < 0) & (sn2 < 1e-4)
    tiny = torch.finfo(R.dtype).tiny
    sn = torch.sqrt(torch.where(sn2 > tiny, sn2, torch.ones_like(sn2)))
    sn = torch.where(sn2 > tiny, sn, torch.zeros_like(sn))
    theta = torch.atan2(sn, c)
    small = sn2 < _small_threshold(R.dtype)
    safe_sn = torch.where(small, torch.ones_like(sn), sn)
    # theta / sin(theta) as a series in sin^2(theta) when theta is small (c > 0 there).
    factor = torch.where(small, 1 + sn2 / 6 + 3 * sn2**2 / 40, theta / safe_sn)
    regular = s * factor[..., None]
    # Near pi: (R + R^T) / 2 - c I = (1 - c) k k^T; take the column with the largest diagonal entry.
    eye = torch.eye(3, dtype=R.dtype, device=R.device)
    sym = (R + R.transpose(-1, -2)) / 2 - c[..., None, None] * eye
    diag = torch.diagonal(sym, dim1=-2, dim2=-1)
    j = diag.argmax(-1, keepdim=True)
    col = torch.gather(sym, -1, j[..., None].expand(*sym.shape[:-1], 1))[..., 0]
    djj = torch.gather(diag, -1, j)[..., 0]
    denom = torch.where(near_pi, (1 - c) * djj, torch.ones_like(c)).clamp_min(tiny)
    axis = col / torch.sqrt(denom)[..., None]
    axis = torch.where(((axis * s).sum(-1) < 0)[..., None], -axis, axis)
    return torch.where(near_pi[..., None], axis * theta[..., None], regular)


def se3_log(T: torch.Tensor) -> torch.Tensor:
    """(..., 4, 4) transforms -> (..., 6) twists [v, w], the inverse of `se3_exp`."""
    w = so3_log(T[..., :3, :3])
    theta2 = (w * w).sum(-1)
    a, b = _exp_coefficients(theta2)
    small = theta2 < _small_threshold(T.dtype)
    safe_t2 = torch.where(small, torch.ones_like(theta2), theta2)
    safe_b = torch.where(small, torch.ones_like(b), b)
    # V^-1 = I - W / 2 + d W^2 with d = (1 - a / (2 b)) / theta^2.
    d = torch.where(small, 1 / 12 + theta2 / 720 + theta2**2 / 30240, (1 - a / (2 * safe_b)) / safe_t2)
    W = hat(w)
    eye = torch.eye(3, dtype=T.dtype, device=T.device).expand_as(W)
    V_inv = eye - W / 2 + d[..., None, None] * (W @ W)
    v = (V_inv @ T[..., :3, 3:4])[..., 0]
    return torch.cat((v, w), dim=-1)


def from_rt(R: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) rotation and (..., 3) translation -> (..., 4, 4) transform."""
    top = torch.cat((R, t[..., None]), dim=-1)
    bottom = torch.zeros(*R.shape[:-2], 1, 4, dtype=R.dtype, device=R.device)
    bottom[..., 0, 3] = 1
    return torch.cat((top, bottom), dim=-2)


def identity(*batch: int, dtype: torch.dtype = torch.float32, device: torch.device | str | None = None) -> torch.Tensor:
    """(*batch, 4, 4) identity transforms."""
    return torch.eye(4, dtype=dtype, device=device).expand(*batch, 4, 4).clone()


def compose(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """a @ b for (..., 4, 4) transforms (apply b first)."""
    return a @ b


def inverse(T: torch.Tensor) -> torch.Tensor:
    """(..., 4, 4) rigid transforms -> their inverses, using R^T (no general matrix inverse)."""
    Rt = T[..., :3, :3].transpose(-1, -2)
    return from_rt(Rt, -(Rt @ T[..., :3, 3:4])[..., 0])


def transform_points(T: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """Apply (..., 4, 4) transforms to (..., N, 3) points.

    As one fused multiply-add with the contiguous (..., 4, 3) block [R^T; t^T] (`baddbmm` for a batch of
    clouds): on CPU about 1.4 x faster than `points @ R^T + t` with the strided transpose. (ICP's inner loop
    works on coordinate planes instead, with its own transform.)"""
    M = T[..., :3, :].transpose(-1, -2).contiguous()
    if points.ndim == 3 and M.ndim == 3:
        return torch.baddbmm(M[:, 3:], points, M[:, :3])
    return points @ M[..., :3, :] + M[..., 3:, :]


def rotation_angle_sq(R: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (...,) squared rotation angle in rad^2, smooth (and zero with zero gradient) at identity."""
    w = so3_log(R)
    return (w * w).sum(-1)
