"""The normal of many 3 x 3 covariances and its first-order Jacobian, compiled (numba), without gradient.

`normals._normal_of_covariance` needs, for every pixel or neighbourhood, the smallest-eigenvalue eigenvector
n0 of its covariance C and the constant J = (I - n0 n0^T) (C - l0 I + tr(C) n0 n0^T + floor I)^-1 through
which torch differentiates it. Written as batched torch operations on (N, 3, 3) tensors that is some fifty
small operations whose count, not their arithmetic, costs the time (a range image's window normals: about
0.17 s of a 0.41 s SLAM loss on AE_lidar's batches); here it is one loop over the matrices, in float64, with
the same formulas in the same order:

    q = tr(C) / 3, p = |C - q I|_F / sqrt(6), l0 = q + 2 p cos(acos(det((C - q I) / p) / 2) / 3 + 2 pi / 3)
    (the trigonometric smallest eigenvalue), n0 = the largest of the three cross products of two rows of
    C - l0 I, normalised; then l0 = n0^T C n0 again and J from the adjugate of the shifted matrix.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _cross(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> tuple[float, float, float, float]:
    """(a x b, |a x b|^2) of two rows."""
    x, y, z = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return x, y, z, x * x + y * y + z * z


@numba.njit(cache=True)
def _smallest_eigenvector(c: np.ndarray) -> tuple[float, float, float]:
    """The unit eigenvector of the symmetric PSD 3 x 3 `c`'s smallest eigenvalue (NaN for NaN input)."""
    c00, c01, c02, c11, c12, c22 = c[0, 0], c[0, 1], c[0, 2], c[1, 1], c[1, 2], c[2, 2]
    q = (c00 + c11 + c22) / 3.0
    s00, s11, s22 = c00 - q, c11 - q, c22 - q
    frob = (s00 * s00 + c01 * c01 + c02 * c02) + (c[1, 0] * c[1, 0] + s11 * s11 + c12 * c12) \
        + (c[2, 0] * c[2, 0] + c[2, 1] * c[2, 1] + s22 * s22)
    p = max(math.sqrt(frob / 6.0), 1e-30)
    a, b, cc, e, f, i_ = s00 / p, c01 / p, c02 / p, s11 / p, c12 / p, s22 / p
    det = a * (e * i_ - f * f) - b * (b * i_ - cc * f) + cc * (b * f - cc * e)
    r = min(max(det / 2.0, -1.0), 1.0)
    lam = q + 2.0 * p * math.cos(math.acos(r) / 3.0 + 2.0 * math.pi / 3.0)
    m00, m11, m22 = c00 - lam, c11 - lam, c22 - lam
    m10, m20, m21 = c[1, 0], c[2, 0], c[2, 1]
    x, y, z, best = _cross(m00, c01, c02, m10, m11, c12)
    x2, y2, z2, n2 = _cross(m00, c01, c02, m20, m21, m22)
    if n2 > best:
        x, y, z, best = x2, y2, z2, n2
    x2, y2, z2, n2 = _cross(m10, m11, c12, m20, m21, m22)
    if n2 > best:
        x, y, z, best = x2, y2, z2, n2
    length = max(math.sqrt(best), 1e-30)
    return x / length, y / length, z / length


@numba.njit(cache=True)
def _jacobian(c: np.ndarray, n: tuple[float, float, float], trace: float, jac: np.ndarray) -> None:
    """jac <- (I - n n^T) M^-1, M = c - l0 I + trace n n^T + (1e-9 trace + 1e-30) I, l0 = n^T c n
    (M^-1 as its adjugate over its determinant)."""
    lam0 = 0.0
    for i in range(3):
        row = 0.0
        for j in range(3):
            row += c[i, j] * n[j]
        lam0 += n[i] * row
    floor = 1e-9 * trace + 1e-30

    def shifted(i: int, j: int) -> float:
        return (c[i, j] - (lam0 if i == j else 0.0)) + trace * (n[i] * n[j]) + (floor if i == j else 0.0)

    a, b, cc, e, f, i_ = shifted(0, 0), shifted(0, 1), shifted(0, 2), shifted(1, 1), shifted(1, 2), shifted(2, 2)
    A, B, C = e * i_ - f * f, cc * f - b * i_, b * f - cc * e
    E, F, K = a * i_ - cc * cc, b * cc - a * f, a * e - b * b
    det = a * A + b * B + cc * C
    inv = ((A / det, B / det, C / det), (B / det, E / det, F / det), (C / det, F / det, K / det))
    for i in range(3):
        for j in range(3):
            value = 0.0
            for k in range(3):
                value += ((1.0 if i == k else 0.0) - n[i] * n[k]) * inv[k][j]
            jac[i, j] = value


@numba.njit(cache=True)
def normals_and_jacobians(cov: np.ndarray, with_jacobian: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """cov: (N, 3, 3) float64 symmetric PSD -> (n0 (N, 3), jac (N, 3, 3) (zeros without `with_jacobian`),
    trace (N,)): the smallest eigenvalue's unit eigenvector, its first-order Jacobian J and tr(C)."""
    N = cov.shape[0]
    n0 = np.empty((N, 3))
    jac = np.zeros((N, 3, 3))
    trace = np.empty(N)
    for k in range(N):
        c = cov[k]
        trace[k] = c[0, 0] + c[1, 1] + c[2, 2]
        n = _smallest_eigenvector(c)
        n0[k, 0], n0[k, 1], n0[k, 2] = n
        if with_jacobian:
            _jacobian(c, n, trace[k], jac[k])
    return n0, jac, trace
