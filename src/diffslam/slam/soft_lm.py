"""The soft Levenberg-Marquardt schedule (eq. 4-5), written once for both of its iterations.

Each iteration solves `(H + (damping + floor) I) xi = g`, evaluates the look-ahead error `r1` at `exp(xi) T`,
multiplies the damping by eq. 4's soft factor of `r1 - r0` and scales the step by a gate of it. The torch
iteration (`icp._soft_lm_step`, tensors, differentiable when unrolled) and the compiled one
(`projective_kernel.soft_lm`, numba, float64 scalars) both take a `SoftLm`, built from `IcpParams` in one
place (`SoftLm.of`), and call the functions below, which are generic over the arithmetic: the torch iteration
hands them `torch.exp` / `torch.sigmoid` / `torch.clamp` on tensors, the kernel their scalar forms compiled
(`projective_kernel`), so an edit here changes both.

This module imports neither torch nor numba (the ICP entry point imports it; numba loads with the kernel only).
"""

from __future__ import annotations

from typing import NamedTuple

from diffslam.config.slam import IcpParams

FLOOR_SCALE = 1e-6
"""The damping floor's share of the system's mean diagonal entry: it keeps degenerate systems (a plane, no
correspondences) finite without changing well-posed ones."""
FLOOR_OFFSET = 1e-12
"""The damping floor's constant part (a system with no correspondence is all zeros)."""
DIFF_LIMIT = 70.0
"""|r1 - r0| (m^2) is clipped here before the exponentials, so that exp stays finite in float32 too."""


class SoftLm(NamedTuple):
    """The damping schedule and step gate of the soft LM (`IcpParams`' fields of the same names; `paper_gate`:
    `gate == "paper"`). A NamedTuple, so the compiled kernel takes it as one typed argument."""

    initial_damping: float
    lambda_min: float
    lambda_max: float
    D: float
    sigma: float
    paper_gate: bool
    step_sharpness: float
    nu: float

    @classmethod
    def of(cls, params: IcpParams) -> SoftLm:
        """The schedule of `params`: the one place its fields are read for either iteration."""
        return cls(float(params.initial_damping), float(params.lambda_min), float(params.lambda_max),
                   float(params.D), float(params.sigma), params.gate == "paper", float(params.step_sharpness),
                   float(params.nu))


def soft_factors(lm, r0, r1, exp, sigmoid, clip):
    """(damping factor, step gate) of an iterate with errors r0 (current pose) and r1 (look-ahead), m^2.

    Eq. 4's factor `lambda_min + (lambda_max - lambda_min) / (1 + D exp(-sigma (r1 - r0)))` (> 1: the
    look-ahead worsened, the damping grows) and the gate: 'paper' `(1 + exp(-s (r1 - r0)))^(-1/nu)` (eq. 5,
    gradSLAM), else `sigmoid(-s (r1 - r0))`, a soft form of LM's accept rule. `exp`, `sigmoid`, `clip(x, lo,
    hi)`: the arithmetic of the caller's numbers (tensors or compiled scalars)."""
    diff = clip(r1 - r0, -DIFF_LIMIT, DIFF_LIMIT)
    factor = lm.lambda_min + (lm.lambda_max - lm.lambda_min) / (1 + lm.D * exp(-lm.sigma * diff))
    if lm.paper_gate:
        step = (1 + exp(-lm.step_sharpness * diff)) ** (-1.0 / lm.nu)
    else:
        step = sigmoid(-lm.step_sharpness * diff)
    return factor, step


def damping_floor(diagonal_total, size):
    """The floor added to the damping: FLOOR_SCALE times the system's mean diagonal entry `diagonal_total /
    size`, plus FLOOR_OFFSET. The torch solve passes the mean and 1, the kernel the trace and 6: each keeps
    the rounding it has always had (the scale multiplies before the kernel's division)."""
    return FLOOR_SCALE * diagonal_total / size + FLOOR_OFFSET


def converged(longest_step, tolerance):
    """The stopping rule: a tolerance is set and every pair's last applied twist is shorter than it."""
    return tolerance > 0 and longest_step < tolerance
