"""Differentiable point-to-plane ICP, batched over pairs: the entry point `icp`, and the paper's soft
Levenberg-Marquardt (eq. 4, 5) in torch. `select_solver` is the one place that decides what registers a
call: Open3D (`icp_compiled`), the soft LM compiled (`projective_kernel`) or the soft LM in torch (below); both
soft-LM iterations take their damping schedule, step gate, floor and stopping rule from `soft_lm`.

Each iteration: associate (indices without gradient), build the weighted point-to-plane system
`A = [n, p x n]`, `b = n . (d - p)` normalised by the weighted number of correspondences (so residuals are
mean squared distances in m^2 whatever the scan size, and the soft gates stay soft), solve
`(H + damping I) xi = g`, evaluate the look-ahead error `r1` at `exp(xi) T` with the same correspondences,
update the damping by eq. 4's soft factor and move `T <- exp(gate * xi) T` (left-multiplied twist `[v, w]`).

Backward modes: `unroll` keeps the graph of every iteration (the paper); `implicit` iterates without
gradient and takes one differentiable Gauss-Newton step at the solution, whose Jacobian is the implicit
function theorem's, so memory does not grow with the number of iterations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch

from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.slam import se3
from diffslam.slam.association import NearestNeighbourIndex, ProjectiveIndex, WindowIndex
from diffslam.slam.icp_compiled import compiled_icp
from diffslam.slam.normals import pca_normals, range_image_normals, window_normals
from diffslam.slam.point_to_plane import (
    IcpResult,
    check_scans,
    dot,
    point_validity,
    solve_damped,
    to_planes,
    transform_planes,
    warn_if_degenerate,
)
from diffslam.slam.soft_lm import SoftLm, converged, soft_factors
from diffslam.slam.torch_neighbours import TorchNearestNeighbourIndex


@dataclass
class _Target:
    """A target scan prepared once per ICP call: its index, and per point x, y, z, normal, weight packed in
    one (7, B * M) table of coordinate planes (weight zero where there is no return or no normal), so that
    each iteration gathers its correspondences with a single `index_select`, as planes."""

    planes: torch.Tensor  # (7, B * M)
    size: int  # M
    index: NearestNeighbourIndex | TorchNearestNeighbourIndex | ProjectiveIndex | WindowIndex

    def gather(self, idx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(B, N) indices into M -> (points (3, B, N), normals (3, B, N), weights (B, N))."""
        offsets = torch.arange(idx.shape[0], device=idx.device)[:, None] * self.size
        rows = self.planes.index_select(1, (idx + offsets).reshape(-1)).view(7, *idx.shape)
        return rows[:3], rows[3:6], rows[6]


def _prepare_target(points, weights, params: IcpParams, projection) -> _Target:
    valid = point_validity(points, weights)
    organised = points.ndim == 4
    if not organised:
        normals, normal_ok = pca_normals(points, valid, params.normal_neighbours)
    elif params.organised_normals == "window":
        normals, normal_ok = window_normals(points, valid, params.normal_window)
    else:
        normals, normal_ok = range_image_normals(points, valid)
    B = points.shape[0]
    flat = points.reshape(B, -1, 3)
    normals = normals.reshape(B, -1, 3)
    ok = normal_ok.reshape(B, -1)
    w = ok.to(points.dtype) if weights is None else weights.reshape(B, -1) * ok
    if organised and projection is not None and params.association == "projective":
        if (projection.height, projection.width) != tuple(points.shape[1:3]):
            raise DataError(f"projection is {projection.height} x {projection.width} but the scans are "
                            f"{points.shape[1]} x {points.shape[2]}")
        index = (ProjectiveIndex(ok, projection) if params.window == 1
                 else WindowIndex(flat, ok, projection, params.window, params.max_distance))
    else:
        nearest = NearestNeighbourIndex if flat.device.type == "cpu" else TorchNearestNeighbourIndex  # GPU: torch
        index = nearest(flat, ok, params.max_distance)
    planes = torch.cat((flat, normals, w[..., None]), dim=-1).reshape(-1, 7).T.contiguous()
    return _Target(planes, flat.shape[1], index)


def _system(T, src, src_w, target: _Target, max_distance: float):
    """Associate and build the normalised point-to-plane system at pose T.

    src: (3, B, N) source point planes; src_w: (B, N).
    Returns (H (B, 6, 6), g (B, 6), r0 (B,), weighted count (B,), and the pieces the look-ahead needs).
    """
    p = transform_planes(T, src)
    idx, found = target.index.associate(p.permute(1, 2, 0))  # a (B, N, 3) view of the planes
    d, n, tw = target.gather(idx)
    e = d - p
    with torch.no_grad():
        found = found & (dot(e, e) < max_distance**2)
    w = src_w * tw * found
    count = w.sum(-1)
    norm = count.clamp_min(1e-9)
    b = dot(e, n)
    (px, py, pz), (nx, ny, nz) = p, n
    A = torch.stack((nx, ny, nz, py * nz - pz * ny, pz * nx - px * nz, px * ny - py * nx))  # (6, B, N): [n, p x n]
    Aw = A * w
    H = torch.bmm(Aw.transpose(0, 1), A.permute(1, 2, 0)) / norm[:, None, None]
    g = (Aw * b).sum(-1).T / norm[:, None]
    r0 = (w * b * b).sum(-1) / norm
    return H, g, r0, count, (p, d, n, w, norm)


def _lookahead_error(xi, pieces):
    p, d, n, w, norm = pieces
    b1 = dot(d - transform_planes(se3.se3_exp(xi), p), n)
    return (w * b1 * b1).sum(-1) / norm


def _soft_lm_step(T, damping, src, src_w, target, params: IcpParams, lm: SoftLm):
    """One soft-LM iteration -> (new T, new damping, r0, count, H, the applied step's twist norm (B,),
    the step gate (B,))."""
    H, g, r0, count, pieces = _system(T, src, src_w, target, params.max_distance)
    xi = solve_damped(H, g, damping)
    r1 = _lookahead_error(xi, pieces)
    factor, step = soft_factors(lm, r0, r1, torch.exp, torch.sigmoid, torch.clamp)
    applied = step[:, None] * xi
    return se3.se3_exp(applied) @ T, damping * factor, r0, count, H, applied.detach().norm(dim=-1), step


def _torch_iterations(T, src, src_w, target: _Target, params: IcpParams, lm: SoftLm, trace: list | None = None):
    """The soft-LM iterations in torch from T -> (T, r0, count, H of the last iterate, iterations run), with
    gradient where enabled (the unroll backward). trace: a list that gets each iterate's (damping after the
    update, step gate), (B,) each, detached."""
    damping = torch.full((T.shape[0],), lm.initial_damping, dtype=T.dtype, device=T.device)
    done, r0, count, H = 0, None, None, None
    while done < params.iterations:
        T, damping, r0, count, H, moved, step = _soft_lm_step(T, damping, src, src_w, target, params, lm)
        done += 1
        if trace is not None:
            trace.append((damping.detach().clone(), step.detach().clone()))
        if converged(float(moved.max()), params.tolerance):
            break
    return T, r0, count, H, done


def _compiled_iterations(T, src, src_w, target: _Target, params: IcpParams, lm: SoftLm,
                         trace: list | None = None) -> tuple[torch.Tensor, int]:
    """The soft-LM iterations of projective / pixel-window association run by the compiled kernel
    (`projective_kernel.soft_lm`, float64 CPU copies) from T -> (the poses, (B, 4, 4) in T's dtype and
    device, and the iterations run). Without gradient: only for the implicit backward. trace: as
    `_torch_iterations`' (float64)."""
    from diffslam.slam import projective_kernel  # numba loads on first use, not with every ICP import

    index = target.index
    pixel, radius = (index, 0) if isinstance(index, ProjectiveIndex) else (index.pixel, index.radius)
    rows, mids, lo, hi = pixel.grid()
    B = T.shape[0]

    def host(x: torch.Tensor) -> np.ndarray:
        return np.ascontiguousarray(x.detach().to("cpu", torch.float64).numpy())

    record = np.zeros((params.iterations, B, 2))
    poses, done = projective_kernel.soft_lm(
        host(src.permute(1, 2, 0)), host(src_w), host(target.planes.T.reshape(B, target.size, 7)),
        pixel.valid.detach().cpu().numpy(), target.size // pixel.width, pixel.width, rows, mids, lo, hi, radius,
        host(T), lm, params.iterations, float(params.tolerance), float(params.max_distance), record)
    if trace is not None:
        trace.extend((torch.from_numpy(r[:, 0]), torch.from_numpy(r[:, 1])) for r in record[:done])
    return torch.from_numpy(poses).to(dtype=T.dtype, device=T.device), int(done)


Solver = Literal["open3d", "soft_lm_kernel", "soft_lm_torch"]


def select_solver(params: IcpParams, projected: bool) -> Solver:
    """What registers an `icp` call, decided here only. `solver: compiled` with the implicit backward (a
    compiled loop's iterations cannot be unrolled): Open3D's ICP for nearest-neighbour association
    ('open3d'), the soft LM's numba kernel for projective association ('soft_lm_kernel'; `projected`:
    organised scans with a projection, where 'projective' applies; the library does not offer it).
    Otherwise the soft LM in torch ('soft_lm_torch')."""
    if params.solver != "compiled" or params.backward != "implicit":
        return "soft_lm_torch"
    return "soft_lm_kernel" if projected and params.association == "projective" else "open3d"


def resolve_icp_params(config: IcpParams | None) -> IcpParams:
    """The ICP parameters (None -> defaults)."""
    return IcpParams() if config is None else config


def icp(
    source: torch.Tensor,
    target: torch.Tensor,
    source_weights: torch.Tensor | None = None,
    target_weights: torch.Tensor | None = None,
    *,
    init: torch.Tensor | None = None,
    config: IcpParams | None = None,
    projection: SphericalProjection | None = None,
) -> IcpResult:
    """Register each source scan to its target scan.

    source, target: (B, N, 3) clouds (nearest-neighbour association, PCA normals) or (B, H, W, 3) organised
    range-image points (normals per `organised_normals`: PCA over a pixel window or pixel differences;
    projective association when `projection` is given and `association` is "projective", over a
    `window` x `window` pixel search when window > 1, else nearest neighbour over the valid pixels), metres.
    Pixels with no return are zeros. *_weights: (B, N) / (B, H, W) in [0, 1], differentiable.
    init: (B, 4, 4) initial source-to-target transform (identity when None); it gets no gradient.
    Solver (`select_solver` of `config.solver`): Open3D's iterations on CPU copies and the implicit gradient
    (`icp_compiled`), or the soft LM below, its iterations in torch or compiled on CPU float64 copies
    (`_compiled_iterations`). Gradients flow to both scans' points and weights.
    Returns an `IcpResult` whose transform maps source points into the target frame.
    """
    params = resolve_icp_params(config)
    check_scans(source, source_weights, "source")
    check_scans(target, target_weights, "target")
    B = source.shape[0]
    if target.shape[0] != B:
        raise DataError(f"source has {B} scans but target has {target.shape[0]}")
    solver = select_solver(params, target.ndim == 4 and projection is not None)
    if solver == "open3d":
        return compiled_icp(source, target, source_weights, target_weights, init, params)
    T, r0, count, H, done = _soft_lm(source, target, source_weights, target_weights, init, params, projection,
                                     solver)
    warn_if_degenerate(count, H)
    return IcpResult(T, r0, count, done)


def _soft_lm(source, target, source_weights, target_weights, init, params: IcpParams, projection,
             solver: Solver, trace: list | None = None):
    """`icp` by the soft LM (inputs checked) -> (T, r0, count, H, iterations run): the iterations in torch or
    compiled (`solver`), then, with the implicit backward, the differentiable Gauss-Newton step at their
    solution. trace: as `_torch_iterations`'."""
    B = source.shape[0]
    lm = SoftLm.of(params)
    tgt = _prepare_target(target, target_weights, params, projection)
    src = to_planes(source.reshape(B, -1, 3))
    src_valid = point_validity(source, source_weights).reshape(B, -1)
    src_w = src_valid.to(src.dtype) if source_weights is None else source_weights.reshape(B, -1) * src_valid
    T = (se3.identity(B, dtype=src.dtype, device=src.device) if init is None
         else init.detach().to(dtype=src.dtype, device=src.device))
    implicit = params.backward == "implicit"
    if solver == "soft_lm_kernel":
        T, done = _compiled_iterations(T, src, src_w, tgt, params, lm, trace)
    else:
        with torch.set_grad_enabled(torch.is_grad_enabled() and not implicit):
            T, r0, count, H, done = _torch_iterations(T, src, src_w, tgt, params, lm, trace)
    if implicit:
        T = T.detach()
        H, g, r0, count, _ = _system(T, src, src_w, tgt, params.max_distance)
        T = se3.se3_exp(solve_damped(H, g, torch.full((B,), lm.initial_damping, dtype=T.dtype,
                                                      device=T.device))) @ T
    return T, r0, count, H, done
