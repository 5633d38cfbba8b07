"""Parameters of GndNet (Paigwar et al., IROS 2020) and its SLAM branch: grid, widths, loss, selection, schedule.

GndNet's own values (the `paper` scale): a 100 x 100 grid of 1 m cells over [-50, 50) m, 64 pillar
channels, encoder widths 64-128-256, 0.9 SmoothL1 + 0.1 smoothness, SGD 0.01 with StepLR(15, 0.8),
150 epochs (the paper's GndNet + SLAM: warm-up 15, k = 5). The defaults are a smaller CPU scale.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from diffslam.config.base import Section
from diffslam.config.bounds import grid_cells, ordered
from diffslam.config.data import SET_NAMES
from diffslam.config.training import OptimiserParams, TrainingParams, require_slam_epoch
from diffslam.models.params import GndNetModelParams


class GndNetGridParams(Section):
    """The bird's-eye grid the model regresses (sensor frame) and the height band of its input points.

    Metres; GndNet's own: [-50, 50) m, 1 m cells."""

    x_min: float = Field(-20.0, description="rear edge, metres")
    x_max: float = Field(20.0, description="front edge, metres")
    y_min: float = Field(-20.0, description="right edge, metres")
    y_max: float = Field(20.0, description="left edge, metres")
    cell: float = Field(1.0, gt=0, description="cell edge, metres")
    z_min: float = Field(-6.0, description="lowest input point kept, metres")
    z_max: float = Field(4.0, description="highest input point kept, metres")

    @model_validator(mode="after")
    def _ordered(self) -> GndNetGridParams:
        grid_cells(self.x_min, self.x_max, self.y_min, self.y_max, self.cell)  # not empty, not too large
        ordered(self.z_min, self.z_max, "z_min", "z_max")
        return self


class GndNetLossParams(Section):
    """L_model = smoothl1_weight * SmoothL1(elevation) + smoothness_weight * mean |second differences|."""

    smoothl1_weight: float = Field(0.9, ge=0, description="weight of the elevation's SmoothL1")
    smoothness_weight: float = Field(0.1, ge=0, description="weight of the mean |second differences|")
    smoothl1_beta: float = Field(1.0, gt=0, description="SmoothL1's beta, metres (quadratic below it)")


class GndNetSelectionParams(Section):
    """How the SLAM branch picks non-ground points from an elevation map.

    soft: w = sigmoid((z - h(cell) - tau) / temperature), differentiable in h; hard: w = [z > h(cell) + tau],
    as the paper (zero gradient to h). `tau` is also GndNet's evaluation threshold (0.2 m).
    """

    mode: Literal["soft", "hard"] = Field("soft", description="soft (differentiable) | hard (the paper's "
                                          "threshold, zero gradient)")
    tau: float = Field(0.2, description="height above the ground of a non-ground point, metres (also the eval "
                       "threshold)")
    temperature: float = Field(0.1, gt=0, description="of the soft selection's sigmoid, metres")


class GndNetSlamParams(Section):
    """Windows of contiguous training scans for the SLAM loss, and the branch's ICP.

    Contiguous after taking every `frame_step`-th scan. The SLAM branch's range images keep every
    `row_stride`-th beam and `col_stride`-th column (1, 1: the full scan), which bounds the odometry's cost per
    window. `association`, `pixel_window` and `pairs` replace `slam.icp.association`, `slam.icp.window` and
    `slam.icp.pairs` when the task is built (`icp_overrides`).
    """

    window: int = Field(4, ge=2, description="contiguous (every frame_step-th) scans per SLAM window")
    windows_per_batch: int = Field(1, ge=1, description="SLAM windows a batch")
    row_stride: int = Field(2, ge=1, description="the branch's range images keep every n-th beam")
    col_stride: int = Field(4, ge=1, description="the branch's range images keep every n-th column")
    association: Literal["projective", "nearest"] = Field(
        "projective", description="replaces slam.icp.association for the branch: projective (on its strided range "
        "images) | nearest")
    pixel_window: int = Field(3, ge=1, description="replaces slam.icp.window: k of the projective k x k pixel "
                              "search (odd)")
    pairs: Literal["sequential", "batched"] = Field(
        "batched", description="replaces slam.icp.pairs for the branch: batched (one ICP call a window) | sequential")

    @field_validator("pixel_window")
    @classmethod
    def _odd(cls, value: int) -> int:
        if value % 2 == 0:
            raise PydanticCustomError("even_window", "pixel_window must be odd (a window centred on a pixel)")
        return value

    def icp_overrides(self) -> dict[str, object]:
        """The `slam.icp` keys GndNet's branch sets (`diffslam.experiments.common.icp.branch_slam_params`)."""
        return {"association": self.association, "window": self.pixel_window, "pairs": self.pairs}


def _default_training() -> TrainingParams:
    return TrainingParams(epochs=25, warmup_epochs=12, slam_every=4, gamma="auto", batch_size=4,
                          optimiser=OptimiserParams(name="adam", lr=0.003, lr_step_epochs=8, lr_decay=0.5))


class GndNetParams(Section):
    """GndNet (ground elevation from pillars) and its SLAM branch.

    val_sequences: sequences of the set's train split held out as the validation block (the gamma-selection
                   stage scores gamma on them); neither variant trains on them.
    """

    dataset: str = Field("kitti", description="set under data.root (the synthetic SemanticKITTI stand-in)")
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2], min_length=1, description="one run per seed and "
                             "variant")
    frame_step: int = Field(2, ge=1, description="train on every n-th scan (the paper: 2), so SLAM windows are "
                            "contiguous")
    val_sequences: list[str] = Field(default_factory=lambda: ["10"], min_length=1, description="held out of the "
                                     "train split (both variants): the validation block for gamma")
    grid: GndNetGridParams = GndNetGridParams()
    model: GndNetModelParams = Field(GndNetModelParams(), description="GndNet's own: pillar_channels 64, widths "
                                     "[64, 128, 256]")
    loss: GndNetLossParams = GndNetLossParams()
    selection: GndNetSelectionParams = GndNetSelectionParams()
    slam: GndNetSlamParams = GndNetSlamParams()
    training: TrainingParams = Field(default_factory=_default_training, description="the schedule (the paper: 150 "
                                     "epochs, warm-up 15, k 5)")

    @field_validator("dataset")
    @classmethod
    def _known_set(cls, value: str) -> str:
        if value not in SET_NAMES:
            raise PydanticCustomError("unknown_set", "unknown set '{value}' (known: {known})",
                                      {"value": value, "known": ", ".join(SET_NAMES)})
        return value

    _slam_epoch = field_validator("training")(require_slam_epoch)
