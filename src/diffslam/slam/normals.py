"""Surface normals of LiDAR scans, differentiable with respect to the points.

Three sources: the neighbouring pixels of an organised range image (cross product of the horizontal and
vertical differences), principal component analysis (PCA) of the k x k pixel window of an organised range
image (`window_normals`: robust to range noise, no search, box sums), and PCA of the k nearest neighbours of an
unorganised cloud. Normals are unit vectors with arbitrary sign (point-to-plane residuals do not depend on it); a
validity mask marks points whose normal could not be formed.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree

from diffslam.slam.eigen_kernel import normals_and_jacobians
from diffslam.slam.torch_neighbours import knn_indices_torch


def _safe_normalise(v: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """Unit vectors where `valid`, zeros elsewhere, with finite gradients everywhere."""
    n2 = (v * v).sum(-1, keepdim=True)
    ok = valid[..., None] & (n2 > 1e-20)
    n = v / torch.sqrt(torch.where(ok, n2, torch.ones_like(n2)))
    return torch.where(ok, n, torch.zeros_like(n))


def range_image_normals(points: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Normals of organised scans.

    points: (..., H, W, 3) metres; valid: (..., H, W) bool (a return in the pixel).
    The horizontal neighbour wraps around in azimuth; the last row uses the row above.
    Returns (normals (..., H, W, 3), valid (..., H, W)).
    """
    right = torch.roll(points, shifts=-1, dims=-2)
    right_ok = torch.roll(valid, shifts=-1, dims=-1)
    if points.shape[-3] > 1:
        down = torch.cat((points[..., 1:, :, :], points[..., -2:-1, :, :]), dim=-3)
        down_ok = torch.cat((valid[..., 1:, :], valid[..., -2:-1, :]), dim=-2)
    else:
        down, down_ok = points, torch.zeros_like(valid)
    n = torch.linalg.cross(right - points, down - points, dim=-1)
    ok = valid & right_ok & down_ok
    n = _safe_normalise(n, ok)
    return n, ok & (n.abs().sum(-1) > 0)


def knn_indices(points: np.ndarray, valid: np.ndarray, k: int, workers: int = 1) -> np.ndarray:
    """(N, k) indices of each point's k nearest valid points (itself included), -1 where fewer exist."""
    idx_valid = np.flatnonzero(valid)
    out = np.full((len(points), k), -1, dtype=np.int64)
    if len(idx_valid) == 0:
        return out
    tree = cKDTree(points[idx_valid])
    _, nn = tree.query(points, k=min(k, len(idx_valid)), workers=workers)
    nn = nn.reshape(len(points), -1)
    out[:, : nn.shape[1]] = idx_valid[nn]
    return out


def _cross(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Cross product of (..., 3) vectors written out (several times faster on CPU than `linalg.cross`)."""
    ax, ay, az = a.unbind(-1)
    bx, by, bz = b.unbind(-1)
    return torch.stack((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx), dim=-1)


def smallest_eigenvector(cov: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) symmetric PSD matrices -> (..., 3) unit eigenvectors of the smallest eigenvalue.

    Closed form (trigonometric eigenvalues, then the largest cross product of two rows of C - lambda I),
    several times faster than a batched `eigh` on many small matrices; determinant and cross products are
    written out element-wise (faster on CPU than `det` / `linalg.cross` on many tiny matrices). No gradient
    is intended here.
    """
    eye = torch.eye(3, dtype=cov.dtype, device=cov.device)
    q = torch.diagonal(cov, dim1=-2, dim2=-1).sum(-1) / 3
    shifted = cov - q[..., None, None] * eye
    p = torch.sqrt((shifted * shifted).sum((-1, -2)) / 6).clamp_min(1e-30)
    (a, b, c), (_, e, f), (_, _, i) = (row.unbind(-1) for row in (shifted / p[..., None, None]).unbind(-2))
    det = a * (e * i - f * f) - b * (b * i - c * f) + c * (b * f - c * e)
    r = (det / 2).clamp(-1, 1)
    lam = q + 2 * p * torch.cos(torch.acos(r) / 3 + 2 * torch.pi / 3)
    m = cov - lam[..., None, None] * eye
    rows = m.unbind(-2)
    cands = torch.stack([_cross(rows[i], rows[j]) for i, j in ((0, 1), (0, 2), (1, 2))], -2)
    best = (cands * cands).sum(-1).argmax(-1)
    v = torch.gather(cands, -2, best[..., None, None].expand(*best.shape, 1, 3))[..., 0, :]
    return v / v.norm(dim=-1, keepdim=True).clamp_min(1e-30)


def pca_normals(points: torch.Tensor, valid: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Normals of unorganised clouds from the PCA of the k nearest neighbours.

    points: (B, N, 3) metres; valid: (B, N) bool. Neighbour indices come from a KD-tree on the CPU (chunked
    torch distances on other devices, `torch_neighbours`) and carry no gradient; the normal is `neighbourhood_normals`',
    with the eigenvector's exact gradient.
    Returns (normals (B, N, 3), valid (B, N)); fewer than 3 neighbours or a degenerate patch -> invalid.
    """
    B, N, _ = points.shape
    if points.device.type == "cpu":
        workers = torch.get_num_threads()
        pts_np = points.detach().numpy()
        val_np = valid.detach().numpy()
        idx = np.stack([knn_indices(pts_np[b], val_np[b], k, workers) for b in range(B)])
        idx_t = torch.from_numpy(idx)
    else:  # GPU: chunked torch distances on the device, no host round trip
        idx_t = knn_indices_torch(points, valid, k)
    have = idx_t >= 0
    gather = idx_t.clamp_min(0)
    nbrs = points[torch.arange(B, device=points.device)[:, None, None], gather]  # (B, N, k, 3)
    return neighbourhood_normals(nbrs, have.to(points.dtype), valid & (have.sum(-1) >= 3))


def neighbourhood_normals(nbrs: torch.Tensor, wk: torch.Tensor, valid: torch.Tensor
                          ) -> tuple[torch.Tensor, torch.Tensor]:
    """Normals of (..., k, 3) neighbourhoods with (..., k) weights in [0, 1], where `valid` (...): the
    weighted covariance's smallest-eigenvalue eigenvector (`_normal_of_covariance`), differentiable with
    respect to the neighbours' coordinates (the neighbour sets themselves are fixed by the caller)."""
    wk = wk[..., None]
    count = wk.sum(-2).clamp_min(1e-9)
    mean = (nbrs * wk).sum(-2) / count
    centred = (nbrs - mean[..., None, :]) * wk.sqrt()
    cov = centred.transpose(-1, -2) @ centred / count[..., None]
    return _normal_of_covariance(cov, valid)


def _symmetric_inverse(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) symmetric positive definite matrices -> their inverses (adjugate over determinant,
    written out: many tiny matrices are far faster this way than through `linalg.inv` on CPU)."""
    (a, b, c), (_, e, f), (_, _, i) = (row.unbind(-1) for row in m.unbind(-2))
    A, B, C = e * i - f * f, c * f - b * i, b * f - c * e
    E, F, K = a * i - c * c, b * c - a * f, a * e - b * b
    det = (a * A + b * B + c * C)[..., None, None]
    adj = torch.stack((torch.stack((A, B, C), -1), torch.stack((B, E, F), -1), torch.stack((C, F, K), -1)), -2)
    return adj / det


def _normal_of_covariance(cov: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., 3, 3) covariances -> (unit normals (..., 3), valid (...)), with the exact eigenvector gradient.

    The value is the smallest-eigenvalue eigenvector n0 (closed form, no gradient). The gradient is the
    eigenvector's first-order perturbation dn = -(C - l0 I)^+ dC n0, written as n0 - J (C - C.detached) n0
    with the constant J = (I - n0 n0^T) (C - l0 I + tr(C) n0 n0^T)^-1 (the added n0 n0^T term makes the
    matrix invertible and is projected out again). Where the two smallest eigenvalues nearly coincide the
    true derivative is unbounded; a floor of 1e-9 tr(C) on the gap keeps it finite there. Without a gradient
    to take (no grad mode, or `cov` not requiring one: e.g. the normals of fixed target scans) J is not
    formed and a normal counts where it is finite. n0 and J come from one compiled loop on the CPU
    (`eigen_kernel`), from the same formulas as batched torch operations on other devices.
    """
    differentiable = torch.is_grad_enabled() and cov.requires_grad
    with torch.no_grad():
        c = cov.detach().double()
        if c.device.type == "cpu":
            flat = np.ascontiguousarray(c.reshape(-1, 3, 3).numpy())
            n0_np, jac_np, trace_np = normals_and_jacobians(flat, differentiable)
            n0 = torch.from_numpy(n0_np).reshape(c.shape[:-1])
            jac = torch.from_numpy(jac_np).reshape(c.shape)
            trace = torch.from_numpy(trace_np).reshape(c.shape[:-2])
        else:
            n0 = smallest_eigenvector(c)
            trace = torch.diagonal(c, dim1=-2, dim2=-1).sum(-1)
            jac = _eigenvector_jacobian(c, n0, trace) if differentiable else None
        if not differentiable:  # nothing to differentiate: the value alone
            ok = valid & (trace.to(cov.dtype) > 1e-12) & torch.isfinite(n0).all(-1)
            return torch.where(ok[..., None], n0.to(cov.dtype), torch.zeros_like(cov[..., 0])), ok
        jac = jac.to(cov.dtype)
        n0 = n0.to(cov.dtype)
    delta = cov - cov.detach()
    n = n0 - (jac @ (delta @ n0[..., None]))[..., 0]
    ok = valid & (trace.to(cov.dtype) > 1e-12) & torch.isfinite(jac).flatten(-2).all(-1)
    return torch.where(ok[..., None], n, torch.zeros_like(n)), ok


def _eigenvector_jacobian(c: torch.Tensor, n0: torch.Tensor, trace: torch.Tensor) -> torch.Tensor:
    """J = (I - n0 n0^T) (c - l0 I + tr(c) n0 n0^T + floor I)^-1 of (..., 3, 3) float64 covariances
    (`_normal_of_covariance`), as batched torch operations (devices other than the CPU)."""
    lam0 = (n0 * (c @ n0[..., None])[..., 0]).sum(-1)
    eye = torch.eye(3, dtype=c.dtype, device=c.device)
    outer = n0[..., :, None] * n0[..., None, :]
    floor = (1e-9 * trace + 1e-30)[..., None, None]
    m = c - lam0[..., None, None] * eye + trace[..., None, None] * outer + floor * eye
    return (eye - outer) @ _symmetric_inverse(m)


def _box_sum(image: torch.Tensor, window: int) -> torch.Tensor:
    """(..., H, W, C) -> the sum over each pixel's k x k window (azimuth W wraps, rows beyond the image
    count as zero): separable, a cumulative sum and one difference per axis, differentiable."""
    r = window // 2
    W = image.shape[-2]
    wrapped = torch.cat((image[..., W - r:, :], image, image[..., :r, :]), dim=-2)
    zero_col = torch.zeros_like(wrapped[..., :1, :])
    cum = torch.cat((zero_col, wrapped.cumsum(-2)), dim=-2)
    rows = cum[..., window:, :] - cum[..., :-window, :]  # (..., H, W, C)
    pad = torch.zeros_like(rows[..., :r + 1, :, :])
    cum = torch.cat((pad, rows, pad[..., :r, :, :]), dim=-3).cumsum(-3)
    return cum[..., window:, :, :] - cum[..., :-window, :, :]


def window_normals(points: torch.Tensor, valid: torch.Tensor, window: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Normals of organised scans from the PCA of each pixel's k x k window of valid pixels.

    points: (..., H, W, 3) metres; valid: (..., H, W) bool. The window's count, sum and sum of outer
    products come from box sums (O(k) work per pixel, no neighbour tensor), in float64 so that the
    covariance sum / n - mean mean^T keeps a planar patch's millimetre variance at 80 m; fewer than 3
    valid pixels, or a degenerate patch, -> invalid. Returns (normals (..., H, W, 3), valid (..., H, W)).
    """
    p = points.double() * valid[..., None]
    x, y, z = p.unbind(-1)
    moments = torch.stack((valid.double(), x, y, z, x * x, x * y, x * z, y * y, y * z, z * z), dim=-1)
    sums = _box_sum(moments, window)
    count = sums[..., 0].clamp_min(1e-9)
    mean = sums[..., 1:4] / count[..., None]
    second = sums[..., 4:] / count[..., None]
    mx, my, mz = mean.unbind(-1)
    sxx, sxy, sxz, syy, syz, szz = second.unbind(-1)
    cov = torch.stack((
        torch.stack((sxx - mx * mx, sxy - mx * my, sxz - mx * mz), -1),
        torch.stack((sxy - mx * my, syy - my * my, syz - my * mz), -1),
        torch.stack((sxz - mx * mz, syz - my * mz, szz - mz * mz), -1)), -2)
    normals, ok = _normal_of_covariance(cov, valid & (sums[..., 0] >= 3))
    return normals.to(points.dtype), ok
