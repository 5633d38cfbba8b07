"""Surface normals of LiDAR scans, differentiable with respect to the points.

Two sources: the neighbouring pixels of an organised range image (cross product of the horizontal and
vertical differences), and principal component analysis of the k nearest neighbours of an unorganised
cloud. Normals are unit vectors with arbitrary sign (point-to-plane residuals do not depend on it); a
validity mask marks points whose normal could not be formed.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree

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


def smallest_eigenvector(cov: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) symmetric PSD matrices -> (..., 3) unit eigenvectors of the smallest eigenvalue.

    Closed form (trigonometric eigenvalues, then the largest cross product of two rows of C - lambda I),
    several times faster than a batched `eigh` on many small matrices. No gradient is intended here.
    """
    eye = torch.eye(3, dtype=cov.dtype, device=cov.device)
    q = torch.diagonal(cov, dim1=-2, dim2=-1).sum(-1) / 3
    shifted = cov - q[..., None, None] * eye
    p = torch.sqrt((shifted * shifted).sum((-1, -2)) / 6).clamp_min(1e-30)
    r = (torch.linalg.det(shifted / p[..., None, None]) / 2).clamp(-1, 1)
    lam = q + 2 * p * torch.cos(torch.acos(r) / 3 + 2 * torch.pi / 3)
    m = cov - lam[..., None, None] * eye
    rows = m.unbind(-2)
    cands = torch.stack([torch.linalg.cross(rows[i], rows[j], dim=-1) for i, j in ((0, 1), (0, 2), (1, 2))], -2)
    best = (cands * cands).sum(-1).argmax(-1)
    v = torch.gather(cands, -2, best[..., None, None].expand(*best.shape, 1, 3))[..., 0, :]
    return v / v.norm(dim=-1, keepdim=True).clamp_min(1e-30)


def pca_normals(points: torch.Tensor, valid: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Normals of unorganised clouds from the PCA of the k nearest neighbours.

    points: (B, N, 3) metres; valid: (B, N) bool. Neighbour indices come from a KD-tree on the CPU (chunked
    torch distances on other devices, `torch_neighbours`) and carry no gradient. The normal is the
    covariance's smallest-eigenvalue eigenvector n0 (found without gradient),
    refined by one differentiable power step n = normalise((tr(C) I - C) n0): equal to n0 in value, but
    with gradients that stay finite when eigenvalues coincide (where eigh's backward divides by zero).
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
    enough = have.sum(-1) >= 3
    gather = idx_t.clamp_min(0)
    nbrs = points[torch.arange(B, device=points.device)[:, None, None], gather]  # (B, N, k, 3)
    wk = have.to(points.dtype)[..., None]
    count = wk.sum(-2).clamp_min(1)
    mean = (nbrs * wk).sum(-2) / count
    centred = (nbrs - mean[..., None, :]) * wk
    cov = centred.transpose(-1, -2) @ centred / count[..., None]
    with torch.no_grad():
        n0 = smallest_eigenvector(cov.detach().double()).to(points.dtype)
    trace = torch.diagonal(cov, dim1=-2, dim2=-1).sum(-1)
    eye = torch.eye(3, dtype=points.dtype, device=points.device)
    refined = ((trace[..., None, None] * eye - cov) @ n0[..., None])[..., 0]
    ok = valid & enough & (trace > 1e-12)
    n = _safe_normalise(refined, ok)
    return n, ok & (n.abs().sum(-1) > 0)
