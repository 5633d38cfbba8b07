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
        "compiled",
        description="what iterates (`diffslam.slam.icp.select_solver`): 'compiled', with `backward: implicit`: "
        "the iterations run compiled on CPU float64 copies without gradient, then torch differentiates their "
        "solution by the implicit function theorem (to source points, target points and their normals, "
        "weights): Open3D's point-to-plane `registration_icp` (`iterations`, `max_distance`) for nearest "
        "association, and for `association: projective` on organised scans (a projection given), which the "
        "library does not offer, the soft LM below compiled (`diffslam.slam.projective_kernel`). 'torch': the "
        "soft LM (eq. 4-5) in torch, with `backward` unroll or implicit; `backward: unroll` runs it whatever "
        "this says. Default 'compiled': about Open3D's cost (docs/icp.md)",
    )
    refine_steps: int = Field(
        2, ge=1, description="Open3D's solves, weighted problems: weighted Gauss-Newton steps in torch at "
        "the library's final correspondences (the library takes no weights; the last step carries the "
        "gradient). Unweighted problems take one step, the gradient's",
    )
    iterations: int = Field(10, ge=1, description="LM iterations per scan pair (at most, with a tolerance)")
    tolerance: float = Field(
        0.0, ge=0, description="stop before `iterations` once every pair's last applied step is shorter than "
        "this (norm of the twist [v, w], metres and radians together); 0: always `iterations` (the paper). "
        "Default 0: on the trained AE_lidar / DSLR outputs of their own SLAM batches the 10th step is still "
        "up to 4 cm long (GndNet's converge), so 1e-3 saves no training time there (benchmarks/"
        "bench_train.py --init), while target scans converge in 3-5 steps (the reference trajectories, the "
        "slam-branch check: about 20 % faster at 1e-3)",
    )
    max_distance: float = Field(1.0, gt=0, description="maximum correspondence distance, metres")
    initial_damping: float = Field(1e-4, ge=0, description="LM damping at the first iteration (authors: 1e-4)")
    lambda_min: float = Field(0.5, gt=0, description="damping factor when the look-ahead improves")
    lambda_max: float = Field(2.0, gt=0, description="damping factor when the look-ahead worsens")
    D: float = Field(1.0, gt=0, description="eq. 4's D (gradSLAM fixes it to 1)")
    sigma: float = Field(1.0, gt=0, description="sharpness of the damping gate, 1/m^2 (gradSLAM's B)")
    gate: Literal["paper", "accept"] = Field(
        "paper",
        description="step gate: 'paper' (1 + exp(-s (r1 - r0)))^(-1/nu) as eq. 5 / gradSLAM, "
        "'accept' sigmoid(s (r0 - r1)), a soft form of LM's accept rule. Default 'paper': on the KITTI "
        "pairs of benchmarks/bench_icp.py it is within 0.01 cm of Open3D's converged pose after 10 iterations, "
        "'accept' within 0.2-1.7 cm (s = 1e4 .. 1)",
    )
    step_sharpness: float = Field(1.0, gt=0, description="s of the step gate, 1/m^2 (gradSLAM's B2)")
    nu: float = Field(200.0, gt=0, description="gradSLAM's exponent of the 'paper' step gate")
    backward: Literal["unroll", "implicit"] = Field(
        "implicit",
        description="'unroll': backpropagate through every iteration (the paper, gradSLAM); 'implicit': "
        "iterate without gradient, then one differentiable Gauss-Newton step at the solution (the implicit "
        "function theorem's Jacobian; memory flat in the iterations). Default 'implicit': on the trained "
        "baselines' own SLAM batches (benchmarks/studies/bench_slam_backward.py, 8 batches) the two gradients "
        "agree (median cosine 0.989 GndNet, 0.989 AE_lidar, 0.999 DSLR; median norm ratio 1.00-1.04) and "
        "implicit costs 0.64-0.72 x unroll's forward + backward. The forward soft-LM iterations are the same",
    )
    association: Literal["nearest", "projective"] = Field(
        "nearest",
        description="correspondences of organised scans: 'nearest' (KD-tree nearest neighbour over the valid "
        "pixels; range-image normals) or 'projective' (the target pixel a source point projects into, needs "
        "the projection). Default 'nearest': on the synthetic kitti set's static points, scan pairs 1-2 m "
        "apart, it lands 1-8 cm from the true motion after 10-20 iterations, 'projective' 18-50 cm (projective "
        "pairs do better on large rotations, >= 0.3 rad, of a sparse room: tests/slam/test_icp.py)",
    )
    window: int = Field(
        1, ge=1, description="k of the projective association's k x k pixel window (odd): each source point "
        "takes the nearest valid target point among the k x k pixels around the one it projects into "
        "(1: that pixel only, the classic projective ICP)",
    )
    organised_normals: Literal["differences", "window"] = Field(
        "window",
        description="normals of organised scans: 'differences' (cross product of the right and lower "
        "neighbour's differences) or 'window' (PCA over the normal_window x normal_window pixels). Default "
        "'window': on benchmarks/bench_slam_branch.py's carla64 crops (22 pairs, 10 iterations, identity "
        "start) projective ICP's median step-length error with range noise 0.2 m is 2.4 % with these "
        "normals and 22.2 % with 'differences' (blurred scans 3.0 % vs 4.1 %, targets 1.0 % vs 1.2 %)",
    )
    normal_window: int = Field(5, ge=3, description="k of the k x k window of the 'window' normals (odd)")
    normal_neighbours: int = Field(20, ge=3, description="k of the k-nearest-neighbour PCA normals (clouds)")
    pairs: Literal["sequential", "batched"] = Field(
        "sequential",
        description="odometry over windows: 'sequential' (one ICP call per step t over all windows, started "
        "from the previous step's motion) or 'batched' (all B x (T-1) pairs of the windows in one ICP call, "
        "started from the identity: no per-step Python loop, each scan prepared as a target once)",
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
        "waypoint",
        description="'waypoint': eq. 3, mean over way-points of squared translation error plus rotation_weight "
        "times squared rotation angle; 'relative_se2': the authors' code, MSE of per-step (x, y, yaw)",
    )
    rotation_weight: float = Field(1.0, ge=0, description="weight of the squared rotation error, m^2/rad^2")


class SlamParams(Section):
    """The `slam` section of params.yaml."""

    icp: IcpParams = IcpParams()
    loss: LossParams = LossParams()
