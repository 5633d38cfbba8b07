"""Parameters of navigation on translated scans with KISS-ICP (Table 3).

KISS-ICP is an independent odometry (not the differentiable one used in training), run on the metric
point clouds of DSLR's translated static scans, the raw dynamic scans and the true static scans.
"""

from __future__ import annotations

from pydantic import Field

from diffslam.config.base import Section


class NavigationParams(Section):
    """The `navigation` section of params.yaml."""

    runs: dict[str, list[str]] = Field(
        default_factory=lambda: {"carla64": ["0", "1", "2", "3"], "ard16": ["3"]},
        description="SLAM runs per dataset",
    )
    max_frames: int = Field(150, ge=2, description="frames of each run given to KISS-ICP (the first ones)")
    max_range_m: float = Field(80.0, gt=0)
    min_range_m: float = Field(2.0, ge=0)
    voxel_size_m: float = Field(1.0, gt=0, description="KISS-ICP map voxel; its default is max_range / 100")
    max_points_per_voxel: int = Field(20, ge=1)
    initial_threshold_m: float = Field(2.0, gt=0)
    min_motion_th_m: float = Field(0.1, ge=0)
    rpe_delta: int = Field(1, ge=1, description="RPE pair spacing in frames")
    align: str = Field("se3", pattern="^(se3|sim3|origin|none)$", description="trajectory alignment before ATE")
