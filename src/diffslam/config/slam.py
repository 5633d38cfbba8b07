"""Parameters of the differentiable ICP (soft Levenberg-Marquardt) and the SLAM loss.

The soft LM follows the paper's eq. 4-5 in gradSLAM's multiplicative form: each iteration the damping is
multiplied by `lambda_min + (lambda_max - lambda_min) / (1 + D * exp(-sigma * (r1 - r0)))` and the step is
scaled by a gate of `r1 - r0` (`r0`, `r1`: weighted mean squared point-to-plane residuals, m^2, at the current
and the look-ahead pose).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from diffslam.config.base import Section

RENAMED_BACKENDS = {"open3d": "compiled", "torch": "torch"}
"""The old key `backend`'s values under its new name `solver`."""


class IcpParams(Section):
    """Point-to-plane ICP: Open3D's iterations with the implicit gradient, or the soft Levenberg-Marquardt."""

    solver: Literal["compiled", "torch"] = Field(
        "compiled", description="compiled (Open3D, or for projective association the soft LM's kernel) | torch (the "
        "soft LM)",
    )
    refine_steps: int = Field(
        2, ge=1, description="compiled solver, weighted problems: weighted Gauss-Newton steps in torch after the "
        "library",
    )
    iterations: int = Field(10, ge=1, description="LM iterations per scan pair (at most, with a tolerance)")
    tolerance: float = Field(
        0.0, ge=0, description="> 0: stop once every pair's step is shorter (m + rad); 0: always `iterations` (the "
        "paper)",
    )
    max_distance: float = Field(1.0, gt=0, description="maximum correspondence distance, metres")
    initial_damping: float = Field(1e-4, ge=0, description="LM damping at the first iteration (authors: 1e-4)")
    lambda_min: float = Field(0.5, gt=0, description="damping factor when the look-ahead improves")
    lambda_max: float = Field(2.0, gt=0, description="damping factor when the look-ahead worsens")
    D: float = Field(1.0, gt=0, description="eq. 4's D (gradSLAM fixes it to 1)")
    sigma: float = Field(1.0, gt=0, description="sharpness of the damping gate, 1/m^2 (gradSLAM's B)")
    gate: Literal["paper", "accept"] = Field(
        "paper", description="step gate: paper (eq. 5, gradSLAM) | accept (a soft form of LM's accept rule)",
    )
    step_sharpness: float = Field(1.0, gt=0, description="s of the step gate, 1/m^2 (gradSLAM's B2)")
    nu: float = Field(200.0, gt=0, description="gradSLAM's exponent of the 'paper' step gate")
    backward: Literal["unroll", "implicit"] = Field(
        "implicit", description="unroll (the paper: through every iteration) | implicit (one GN step at the solution)",
    )
    association: Literal["nearest", "projective"] = Field(
        "nearest", description="correspondences of organised scans: nearest (KD-tree) | projective (the pixel "
        "projected into)",
    )
    window: int = Field(
        1, ge=1, description="k of the projective association's k x k pixel search (odd; 1: the single pixel)",
    )
    organised_normals: Literal["differences", "window"] = Field(
        "window", description="normals of organised scans: window (PCA over a pixel window) | differences",
    )
    normal_window: int = Field(5, ge=3, description="k of the k x k window of the 'window' normals (odd)")
    normal_neighbours: int = Field(20, ge=3, description="k of the k-nearest-neighbour PCA normals (clouds)")
    pairs: Literal["sequential", "batched"] = Field(
        "sequential", description="sequential (one ICP call a step, constant-velocity guess) | batched (all pairs in "
        "one call)",
    )

    @model_validator(mode="before")
    @classmethod
    def _renamed_keys(cls, data):
        if isinstance(data, dict) and "backend" in data:
            new = RENAMED_BACKENDS.get(str(data["backend"]), "compiled | torch")
            raise ValueError(f"'backend' is now 'solver': write 'solver: {new}' (compiled: Open3D for nearest "
                             "association, the soft LM's compiled kernel for projective; torch: the soft LM in torch)")
        return data

    @model_validator(mode="after")
    def _lambda_order(self) -> IcpParams:
        if self.lambda_min > self.lambda_max:
            raise ValueError("lambda_min must not exceed lambda_max")
        if self.window % 2 == 0 or self.normal_window % 2 == 0:
            raise ValueError("window and normal_window must be odd (a window centred on a pixel)")
        return self


class LossParams(Section):
    """The SLAM loss between the trajectory of the model's scans and that of the target scans."""

    mode: Literal["waypoint", "relative_se2"] = Field(
        "waypoint", description="waypoint (eq. 3: squared translation + rotation errors) | relative_se2 (authors' "
        "code: per-step MSE)",
    )
    rotation_weight: float = Field(1.0, ge=0, description="weight of the squared rotation error, m^2/rad^2")


class SlamParams(Section):
    """The differentiable SLAM of the SLAM loss: its ICP and the loss itself."""

    icp: IcpParams = IcpParams()
    loss: LossParams = LossParams()
