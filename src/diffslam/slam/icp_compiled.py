"""Point-to-plane ICP solved by Open3D and differentiated in torch by the implicit function theorem.

ICP's correspondences are discrete, so the converged pose depends on the inputs only through the point
coordinates, normals and weights at the final correspondences; where the iterations ran does not matter to
the gradient. Open3D's `registration_icp` (point-to-plane, `iterations`, `max_distance`) runs on CPU float64
copies of the valid points (a return with weight > 0; a target point also needs a normal). Torch then takes
Gauss-Newton steps at Open3D's final correspondences on the inputs' device and dtype: `refine_steps - 1`
without gradient (weighted problems only: the library takes no weights), then one with it. At the fixed point
the normalised Gauss-Newton gradient g(theta) = sum_i w_i A_i b_i / W vanishes (A_i = [n_i, p_i x n_i],
b_i = (d_i - p_i) . n_i), so that step's Jacobian H^-1 dg/dtheta (H = sum_i w_i A_i A_i^T / W) is the implicit
function theorem's: its backward is -u^T dg/dtheta with u = H^-1 dL/dxi, a few batched products over the
correspondences, and nothing of the iterations is kept.

Target normals: of clouds, Open3D's PCA of the `normal_neighbours` nearest neighbours; where the target needs
a gradient, torch's PCA of the same neighbourhoods instead (a KD-tree's, held fixed; `neighbourhood_normals`,
its exact eigenvector gradient), handed to Open3D, so the neighbour search runs once (the two PCAs agree up
to rounding: the poses with and without a target gradient differ in rounding only). Of organised scans, the
torch normals of `organised_normals`, handed to Open3D. Zero-weight points do not enter the library's
problem, so their weights get no gradient (as in the torch soft LM, which drops them from its association too).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
import torch
from scipy.spatial import cKDTree

from diffslam.config.slam import IcpParams
from diffslam.slam import se3
from diffslam.slam.normals import neighbourhood_normals, range_image_normals, window_normals
from diffslam.slam.point_to_plane import (
    IcpResult,
    dot,
    point_validity,
    solve_damped,
    to_planes,
    transform_planes,
    warn_if_degenerate,
)

if TYPE_CHECKING:
    import open3d as o3d


def _open3d():
    """Open3D, imported on first use: with the plotting stack it pulls in it takes about a second to load,
    which every command that imports the ICP without registering through the library would pay."""
    import open3d

    return open3d


def _cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    o3d = _open3d()
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))


def library_solve(src: np.ndarray, src_ok: np.ndarray, tgt: np.ndarray, tgt_ok: np.ndarray,
                  tgt_normals: np.ndarray | None, init: np.ndarray, params: IcpParams
                  ) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray], np.ndarray | None]:
    """Open3D's point-to-plane ICP, pair by pair, on float64 arrays.

    src (B, N, 3), src_ok (B, N) bool; tgt (B, M, 3), tgt_ok (B, M); tgt_normals (B, M, 3) or None (Open3D
    estimates them from `normal_neighbours` neighbours); init (B, 4, 4).
    Returns (transforms (B, 4, 4), per pair the (K_b,) source and target indices of its final
    correspondences (within `max_distance` at the returned transform), and, when Open3D estimated the
    normals, (B, M, 3) of them (zeros where not valid)). A pair with no source point or fewer than 3 target
    points keeps `init` and has no correspondences; a non-finite library solution is replaced by `init`.
    """
    B = src.shape[0]
    transforms = init.copy()
    src_idx, tgt_idx = [], []
    estimated = None if tgt_normals is not None else np.zeros_like(tgt)
    o3d = _open3d()
    reg = o3d.pipelines.registration
    criteria = reg.ICPConvergenceCriteria(1e-12, 1e-12, params.iterations)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        for b in range(B):
            s_ids, t_ids = np.flatnonzero(src_ok[b]), np.flatnonzero(tgt_ok[b])
            pairs = np.zeros((0, 2), dtype=np.int64)
            if len(s_ids) and len(t_ids) >= 3:
                a, c = _cloud(src[b][s_ids]), _cloud(tgt[b][t_ids])
                if tgt_normals is None:
                    c.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(params.normal_neighbours))
                    estimated[b, t_ids] = np.asarray(c.normals)
                else:
                    c.normals = o3d.utility.Vector3dVector(tgt_normals[b][t_ids])
                result = reg.registration_icp(a, c, params.max_distance, init[b],
                                              reg.TransformationEstimationPointToPlane(), criteria)
                if not np.isfinite(result.transformation).all():  # a singular system the library did not catch
                    result = reg.evaluate_registration(a, c, params.max_distance, init[b])
                transforms[b] = result.transformation
                pairs = np.asarray(result.correspondence_set, dtype=np.int64).reshape(-1, 2)
            src_idx.append(s_ids[pairs[:, 0]])
            tgt_idx.append(t_ids[pairs[:, 1]])
    return transforms, src_idx, tgt_idx, estimated


def _pad(rows: list[np.ndarray], device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """Ragged (K_b,) index arrays -> ((B, K) int64 zero-padded, (B, K) bool mask of the real entries)."""
    K = max(1, max(len(r) for r in rows))
    out = np.zeros((len(rows), K), dtype=np.int64)
    mask = np.zeros((len(rows), K), dtype=bool)
    for b, r in enumerate(rows):
        out[b, :len(r)], mask[b, :len(r)] = r, True
    return torch.from_numpy(out).to(device), torch.from_numpy(mask).to(device)


def _gather(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """(B, M, C) values at (B, K) indices -> (B, K, C)."""
    return torch.gather(x, 1, idx[..., None].expand(-1, -1, x.shape[-1]))


def _cloud_normals(tgt: torch.Tensor, tgt_np: np.ndarray, tgt_ok: np.ndarray, k: int) -> torch.Tensor:
    """Differentiable PCA normals (B, M, 3) of every valid target point (zeros elsewhere), each from its k
    nearest valid target points (the neighbourhoods Open3D's `estimate_normals` takes; found by a KD-tree on
    every core the process may use, as Open3D's search does, then held fixed), with the eigenvector's exact
    gradient (`neighbourhood_normals`)."""
    B, M = tgt_ok.shape
    k = max(1, min(k, M))
    nbr = np.zeros((B, M, k), dtype=np.int64)
    have = np.zeros((B, M, k), dtype=bool)
    workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else -1
    for b in range(B):
        ids = np.flatnonzero(tgt_ok[b])
        if len(ids) == 0:
            continue
        kk = min(k, len(ids))
        _, nn = cKDTree(tgt_np[b][ids]).query(tgt_np[b][ids], k=kk, workers=workers)
        nbr[b, ids, :kk], have[b, ids, :kk] = ids[nn.reshape(len(ids), kk)], True
    nbr_t = torch.from_numpy(nbr).to(tgt.device)
    have_t = torch.from_numpy(have).to(tgt.device)
    nbrs = _gather(tgt, nbr_t.reshape(B, -1)).reshape(B, M, k, 3)
    normals, ok = neighbourhood_normals(nbrs, have_t.to(tgt.dtype), have_t.sum(-1) >= 3)
    return normals * ok[..., None]


def _gauss_newton(T: torch.Tensor, s: torch.Tensor, d: torch.Tensor, n: torch.Tensor, w: torch.Tensor):
    """One Gauss-Newton step of the normalised point-to-plane problem at fixed correspondences.

    T (B, 4, 4); s, d, n: (3, B, K) source points, target points, target normals as coordinate planes;
    w: (B, K) weights. Returns (exp(xi) T, H (B, 6, 6), r0 (B,) weighted mean squared residual at T, W (B,)).
    """
    p = transform_planes(T, s)
    b = dot(d - p, n)
    (px, py, pz), (nx, ny, nz) = p, n
    A = torch.stack((nx, ny, nz, py * nz - pz * ny, pz * nx - px * nz, px * ny - py * nx))  # (6, B, K)
    count = w.sum(-1)
    norm = count.clamp_min(1e-9)
    Aw = A * w
    H = torch.bmm(Aw.transpose(0, 1), A.permute(1, 2, 0)) / norm[:, None, None]
    g = (Aw * b).sum(-1).T / norm[:, None]
    r0 = (w * b * b).sum(-1) / norm
    xi = solve_damped(H, g, torch.zeros_like(count))
    return se3.se3_exp(xi) @ T, H, r0, count


def _organised_normals(target: torch.Tensor, valid: torch.Tensor, params: IcpParams):
    if params.organised_normals == "window":
        return window_normals(target, valid, params.normal_window)
    return range_image_normals(target, valid)


def compiled_icp(source: torch.Tensor, target: torch.Tensor, source_weights: torch.Tensor | None,
                 target_weights: torch.Tensor | None, init: torch.Tensor | None, params: IcpParams) -> IcpResult:
    """`icp` when `select_solver` picks Open3D (inputs already checked; shapes, units and result as `icp`).

    `IcpResult.iterations` is the cap handed to the library (Open3D stops earlier once its fitness and
    residual stop changing, and does not report how many it ran)."""
    B, dtype, device = source.shape[0], source.dtype, source.device
    src = source.reshape(B, -1, 3)
    src_valid = point_validity(source, source_weights).reshape(B, -1)
    src_w = src_valid.to(dtype) if source_weights is None else source_weights.reshape(B, -1) * src_valid
    tgt_valid = point_validity(target, target_weights)
    tgt = target.reshape(B, -1, 3)
    tgt_grad = torch.is_grad_enabled() and target.requires_grad
    normals = None
    if target.ndim == 4:
        with torch.set_grad_enabled(tgt_grad):
            normals, normal_ok = _organised_normals(target, tgt_valid, params)
        normals, tgt_ok = normals.reshape(B, -1, 3), normal_ok.reshape(B, -1)
    else:
        tgt_ok = tgt_valid
    tgt_w = tgt_ok.to(dtype) if target_weights is None else target_weights.reshape(B, -1) * tgt_ok
    T0 = se3.identity(B, dtype=torch.float64) if init is None else init.detach().cpu().double()
    tgt_np = tgt.detach().cpu().double().numpy()
    tgt_ok_np = tgt_ok.cpu().numpy()
    if normals is None and tgt_grad:  # the same PCA in torch, so that it carries the target's gradient
        normals = _cloud_normals(tgt, tgt_np, tgt_ok_np, params.normal_neighbours)
    transforms, src_rows, tgt_rows, estimated = library_solve(
        src.detach().cpu().double().numpy(), src_valid.cpu().numpy(), tgt_np, tgt_ok_np,
        None if normals is None else normals.detach().cpu().double().numpy(), T0.numpy(), params)
    cs, found = _pad(src_rows, device)
    ct, _ = _pad(tgt_rows, device)
    if normals is not None:
        n = _gather(normals, ct)
    else:
        n = _gather(torch.from_numpy(estimated).to(device=device, dtype=dtype), ct)
    w = _gather(src_w[..., None], cs)[..., 0] * _gather(tgt_w[..., None], ct)[..., 0] * found
    s, d, n = to_planes(_gather(src, cs)), to_planes(_gather(tgt, ct)), to_planes(n)
    T = torch.from_numpy(transforms).to(device=device, dtype=dtype)
    weighted = source_weights is not None or target_weights is not None
    with torch.no_grad():
        for _ in range(params.refine_steps - 1 if weighted else 0):
            T = _gauss_newton(T, s.detach(), d.detach(), n.detach(), w.detach())[0]
    T, H, r0, count = _gauss_newton(T, s, d, n, w)
    warn_if_degenerate(count, H)
    return IcpResult(T, r0, count, params.iterations)
