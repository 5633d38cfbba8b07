"""A SLAM branch's ICP parameters: the shared `slam.icp` with the keys the branch sets for itself.

Each experiment's branch section names its own ICP keys (`icp_overrides`: GndNet's `gndnet.slam` its
association and pixel window, the range images' `range_images.slam` their association and pairing); this is
the one place they replace `slam.icp`'s, once, when a task is built, so that the branch's odometry in
training, in the reference trajectories and in the accuracy check on the models' outputs is the same.
"""

from __future__ import annotations

from typing import Any, Protocol

from diffslam.config.slam import SlamParams


class BranchIcp(Protocol):
    """A SLAM branch's params section: the `slam.icp` keys it sets, as a mapping key -> value."""

    def icp_overrides(self) -> dict[str, Any]: ...


def branch_slam_params(slam: SlamParams, branch: BranchIcp) -> SlamParams:
    """`slam` with `branch.icp_overrides()` replacing the keys of `slam.icp` (the rest of `slam` as it is)."""
    icp = slam.icp.model_copy(update=branch.icp_overrides())
    return slam.model_copy(update={"icp": icp})
