"""The soft Levenberg-Marquardt iterations of projective / pixel-window ICP, compiled (numba), without gradient.

The torch iteration (`icp._soft_lm_step`) on organised scans is about a thousand small tensor operations, so
its cost is the operations' count, not the arithmetic (GndNet's SLAM windows: 32 x 128 points, about 7 ms a
system). With the implicit backward the iterations need no graph: only the pose they converge to matters, and
the differentiable Gauss-Newton step at that pose is taken in torch afterwards. This module runs the same
iteration in one compiled loop per pair, in float64:

    associate each source point (projected into the target's pixel grid, then the nearest valid target point
    among the k x k pixels around it, azimuth wrapping, beams not), gate at `max_distance`, build the
    normalised weighted point-to-plane system (H, g, r0), solve (H + (damping + floor) I) xi = g, evaluate the
    look-ahead error r1 at exp(xi) T with the same correspondences, and move T <- exp(gate(r1 - r0) xi) T with
    the damping scaled by eq. 4's soft factor,

with the same association rule as the torch code, and its schedule, gate, damping floor and stopping rule
from `soft_lm` (the functions both iterations call, compiled here), so the two solve the same problem and
differ in rounding only (the torch iteration runs in the scans' dtype). Points of zero weight are skipped
(they add nothing to the system).

numba's cache checks only the file a function is defined in, and this kernel's cached code holds
`soft_lm`'s compiled formulas: `drop_stale_cache` discards it when soft_lm.py's source changes.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numba
import numpy as np

from diffslam.slam import soft_lm as schedule

MIN_THETA2 = 1e-6
"""theta^2 below which se(3)'s exponential uses its Taylor series (float64)."""


@numba.njit(cache=True)
def _exp(x: float) -> float:
    return math.exp(x)


@numba.njit(cache=True)
def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


@numba.njit(cache=True)
def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


_soft_factors = numba.njit(cache=True)(schedule.soft_factors)
_damping_floor = numba.njit(cache=True)(schedule.damping_floor)
_converged = numba.njit(cache=True)(schedule.converged)


@numba.njit(cache=True)
def _se3_exp(xi: np.ndarray) -> np.ndarray:
    """(6,) twist [v, w] -> (4, 4) transform: R = I + a W + b W^2, t = (I + b W + c W^2) v."""
    wx, wy, wz = xi[3], xi[4], xi[5]
    theta2 = wx * wx + wy * wy + wz * wz
    if theta2 < MIN_THETA2:
        a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0
        b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0
        c = 1.0 / 6.0 - theta2 / 120.0 + theta2 * theta2 / 5040.0
    else:
        theta = math.sqrt(theta2)
        a = math.sin(theta) / theta
        b = 2.0 * math.sin(theta / 2.0) ** 2 / theta2
        c = (1.0 - a) / theta2
    W = np.zeros((3, 3))
    W[0, 1], W[0, 2], W[1, 0], W[1, 2], W[2, 0], W[2, 1] = -wz, wy, wz, -wx, -wy, wx
    W2 = W @ W
    out = np.eye(4)
    for i in range(3):
        for j in range(3):
            eye = 1.0 if i == j else 0.0
            out[i, j] = eye + a * W[i, j] + b * W2[i, j]
    for i in range(3):
        t = 0.0
        for j in range(3):
            eye = 1.0 if i == j else 0.0
            t += (eye + b * W[i, j] + c * W2[i, j]) * xi[j]
        out[i, 3] = t
    return out


@numba.njit(cache=True)
def _solve_spd(M: np.ndarray, g: np.ndarray) -> np.ndarray:
    """(6, 6) symmetric positive-definite M, (6,) g -> M^-1 g by Cholesky."""
    L = np.zeros((6, 6))
    for i in range(6):
        for j in range(i + 1):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(max(s, 1e-300))
            else:
                L[i, j] = s / L[j, j]
    y = np.zeros(6)
    for i in range(6):
        s = g[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.zeros(6)
    for i in range(5, -1, -1):
        s = y[i]
        for k in range(i + 1, 6):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


@numba.njit(cache=True)
def _associate(T, src, src_w, table, valid, height, width, rows, tan_mids, tan_lo, tan_hi, radius, max_d2, corr,
               pts):
    """Associate one pair at pose T: fills corr (N,) with target indices (-1: none) and pts (N, 3) with the
    transformed source points."""
    R, t = T[:3, :3], T[:3, 3]
    for i in range(src.shape[0]):
        corr[i] = -1
        if src_w[i] <= 0.0:
            continue
        s = src[i]
        px = R[0, 0] * s[0] + R[0, 1] * s[1] + R[0, 2] * s[2] + t[0]
        py = R[1, 0] * s[0] + R[1, 1] * s[1] + R[1, 2] * s[2] + t[1]
        pz = R[2, 0] * s[0] + R[2, 1] * s[1] + R[2, 2] * s[2] + t[2]
        pts[i, 0], pts[i, 1], pts[i, 2] = px, py, pz
        planar = math.sqrt(px * px + py * py)
        if planar <= 0.0 or pz < tan_lo * planar or pz > tan_hi * planar:  # elevation outside [lo, hi]
            continue
        col = int(math.floor((1.0 - math.atan2(py, px) / math.pi) * 0.5 * width))
        col = min(max(col, 0), width - 1)
        k, top = 0, tan_mids.shape[0]  # the number of mids below el (torch.searchsorted's left rule), by bisection
        while k < top:
            half = (k + top) // 2
            if tan_mids[half] * planar < pz:
                k = half + 1
            else:
                top = half
        row = rows[k]
        best, arg = max_d2, -1
        for dr in range(-radius, radius + 1):
            r = row + dr
            if r < 0 or r >= height:
                continue
            for dc in range(-radius, radius + 1):
                c = col + dc
                c = c + width if c < 0 else (c - width if c >= width else c)
                j = r * width + c
                if not valid[j]:
                    continue
                ex, ey, ez = table[j, 0] - px, table[j, 1] - py, table[j, 2] - pz
                d2 = ex * ex + ey * ey + ez * ez
                if d2 < best:
                    best, arg = d2, j
        corr[i] = arg


@numba.njit(cache=True)
def _pair_weight(i, src_w, table, corr):
    """The weight of source point i's correspondence: its own times its target's (0 without a target)."""
    j = corr[i]
    return 0.0 if j < 0 else src_w[i] * table[j, 6]


@numba.njit(cache=True)
def _plane_residual(table, j, px, py, pz):
    """(target j - point) . target j's normal: the signed point-to-plane distance (m)."""
    return (table[j, 0] - px) * table[j, 3] + (table[j, 1] - py) * table[j, 4] + (table[j, 2] - pz) * table[j, 5]


@numba.njit(cache=True)
def _system(src_w, table, corr, pts):
    """The normalised weighted point-to-plane system of one pair's correspondences:
    (H (6, 6), g (6,), r0, weighted count)."""
    H, g = np.zeros((6, 6)), np.zeros(6)
    A = np.zeros(6)
    r0, count = 0.0, 0.0
    for i in range(corr.shape[0]):
        w = _pair_weight(i, src_w, table, corr)
        if w == 0.0:
            continue
        j = corr[i]
        px, py, pz = pts[i, 0], pts[i, 1], pts[i, 2]
        nx, ny, nz = table[j, 3], table[j, 4], table[j, 5]
        b = _plane_residual(table, j, px, py, pz)
        A[0], A[1], A[2] = nx, ny, nz
        A[3], A[4], A[5] = py * nz - pz * ny, pz * nx - px * nz, px * ny - py * nx
        for u in range(6):
            wa = w * A[u]
            g[u] += wa * b
            for v in range(u + 1):
                H[u, v] += wa * A[v]
        r0 += w * b * b
        count += w
    norm = max(count, 1e-9)
    for u in range(6):
        g[u] /= norm
        for v in range(u + 1):
            H[u, v] /= norm
            H[v, u] = H[u, v]
    return H, g, r0 / norm, count


@numba.njit(cache=True)
def _lookahead(xi, src_w, table, corr, pts, count):
    """The weighted mean squared point-to-plane error after moving the points by exp(xi), same pairs."""
    E = _se3_exp(xi)
    r1 = 0.0
    for i in range(corr.shape[0]):
        w = _pair_weight(i, src_w, table, corr)
        if w == 0.0:
            continue
        p0, p1, p2 = pts[i, 0], pts[i, 1], pts[i, 2]
        b = _plane_residual(table, corr[i], E[0, 0] * p0 + E[0, 1] * p1 + E[0, 2] * p2 + E[0, 3],
                            E[1, 0] * p0 + E[1, 1] * p1 + E[1, 2] * p2 + E[1, 3],
                            E[2, 0] * p0 + E[2, 1] * p1 + E[2, 2] * p2 + E[2, 3])
        r1 += w * b * b
    return r1 / max(count, 1e-9)


@numba.njit(cache=True)
def soft_lm(src, src_w, table, valid, height, width, rows, mids, lo, hi, radius, T0, lm, iterations, tolerance,
            max_distance, trace):
    """Run the soft-LM iterations of B pairs.

    src: (B, N, 3) source points (m); src_w: (B, N) weights (0: no return); table: (B, M, 7) the target
    points' x, y, z, normal and weight (0 without a normal), M = height * width pixels in row-major order;
    valid: (B, M) bool, the pixels a source point may pair with; rows: (height,) the beams in elevation
    order, mids: (height - 1,) elevations (rad) between consecutive beams, lo / hi: the projection's limits;
    radius: k // 2 of the k x k search; T0: (B, 4, 4) initial poses; lm: the `soft_lm.SoftLm` schedule;
    iterations (at most), tolerance (`soft_lm.converged`), max_distance (m): the stopping rule and the
    correspondence gate; trace: (iterations, B, 2), filled per iterate run with each pair's damping after
    the update and its step gate (rows beyond the iterations run are left as given).
    All float64. Returns ((B, 4, 4) poses, iterations run).
    """
    B, N = src.shape[0], src.shape[1]
    T = T0.copy()
    damping = np.full(B, lm.initial_damping)
    corr = np.empty(N, dtype=np.int64)
    pts = np.zeros((N, 3))
    eye = np.eye(6)
    tan_mids, tan_lo, tan_hi = np.tan(mids), math.tan(lo), math.tan(hi)
    done = 0
    while done < iterations:
        moved = 0.0
        for b in range(B):
            _associate(T[b], src[b], src_w[b], table[b], valid[b], height, width, rows, tan_mids, tan_lo,
                       tan_hi, radius, max_distance * max_distance, corr, pts)
            H, g, r0, count = _system(src_w[b], table[b], corr, pts)
            floor = _damping_floor(H[0, 0] + H[1, 1] + H[2, 2] + H[3, 3] + H[4, 4] + H[5, 5], 6.0)
            xi = _solve_spd(H + (damping[b] + floor) * eye, g)
            r1 = _lookahead(xi, src_w[b], table[b], corr, pts, count)
            factor, step = _soft_factors(lm, r0, r1, _exp, _sigmoid, _clip)
            damping[b] *= factor
            trace[done, b, 0], trace[done, b, 1] = damping[b], step
            applied = step * xi
            T[b] = _se3_exp(applied) @ T[b]
            moved = max(moved, math.sqrt((applied * applied).sum()))
        done += 1
        if _converged(moved, tolerance):
            break
    return T, done


def drop_stale_cache(cache: Path, source: Path, module: str) -> bool:
    """Discard `module`'s numba cache in the folder `cache` when `source` changed since it was written: numba
    compares only the stamp of the file a function is defined in, so `soft_lm`'s formulas compiled into this
    kernel's cached code would otherwise stay the old ones. Removes the cache's index files (numba then
    recompiles and rewrites them) and records `source`'s digest beside them. Best effort: a read-only cache
    is left as it is. Returns whether the cache was dropped."""
    digest = hashlib.sha256(source.read_bytes()).hexdigest()
    stamp = cache / f"{module}.{source.stem}.sha256"
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        for index in cache.glob(f"{module}.*.nbi"):
            index.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True


drop_stale_cache(Path(soft_lm._cache._cache_path), Path(schedule.__file__), Path(__file__).stem)
