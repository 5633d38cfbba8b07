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
    """The bird's-eye grid the model regresses (metres, sensor frame) and the height band of its input points."""

    x_min: float = -20.0
    x_max: float = 20.0
    y_min: float = -20.0
    y_max: float = 20.0
    cell: float = Field(1.0, gt=0)
    z_min: float = -6.0
    z_max: float = 4.0

    @model_validator(mode="after")
    def _ordered(self) -> GndNetGridParams:
        grid_cells(self.x_min, self.x_max, self.y_min, self.y_max, self.cell)  # not empty, not too large
        ordered(self.z_min, self.z_max, "z_min", "z_max")
        return self


class GndNetLossParams(Section):
    """L_model = smoothl1_weight * SmoothL1(elevation) + smoothness_weight * mean |second differences|."""

    smoothl1_weight: float = Field(0.9, ge=0)
    smoothness_weight: float = Field(0.1, ge=0)
    smoothl1_beta: float = Field(1.0, gt=0)


class GndNetSelectionParams(Section):
    """How the SLAM branch picks non-ground points from an elevation map.

    soft: w = sigmoid((z - h(cell) - tau) / temperature), differentiable in h; hard: w = [z > h(cell) + tau],
    as the paper (zero gradient to h). `tau` is also GndNet's evaluation threshold (0.2 m).
    """

    mode: Literal["soft", "hard"] = "soft"
    tau: float = 0.2
    temperature: float = Field(0.1, gt=0)


class GndNetSlamParams(Section):
    """Windows of contiguous training scans for the SLAM loss (contiguous after taking every `frame_step`-th).

    The SLAM branch's range images keep every `row_stride`-th beam and `col_stride`-th column (1, 1: the
    full scan), which bounds the odometry's cost per window. `association`, `pixel_window` and `pairs` replace
    `slam.icp.association`, `slam.icp.window` and `slam.icp.pairs` when the task is built (`icp_overrides`).
    """

    window: int = Field(4, ge=2)
    windows_per_batch: int = Field(1, ge=1)
    row_stride: int = Field(2, ge=1)
    col_stride: int = Field(4, ge=1)
    association: Literal["projective", "nearest"] = Field(
        "projective", description="ICP correspondences of the SLAM branch: 'projective' (on the strided range "
        "images, over a pixel_window x pixel_window search) or KD-tree 'nearest'. Default projective, window 3: "
        "on the validation sequence 10 (16 SLAM scans, the trained baseline seed 0) it lands a median step-length "
        "error of 2.2 % on the model's scans and 1.6 % on the targets (KD-tree: 2.1 %, 4.2 %), heading "
        "0.10 / 0.08 deg (0.08 / 0.07), in 0.41 s against the KD-tree's 0.57 s; the single pixel (window 1): 7.1 %, "
        "5.8 % (benchmarks/studies/bench_slam_branch_choices.py)")
    pixel_window: int = Field(3, ge=1, description="k of the projective k x k pixel search (odd)")
    pairs: Literal["sequential", "batched"] = Field(
        "batched", description="replaces slam.icp.pairs for the branch: 'batched' registers the window's pairs "
        "in one ICP call from the identity, 'sequential' one call per step from the previous step's motion. "
        "Default batched: with the trained baseline (seed 0) on the validation sequence 10 (16 SLAM scans) the "
        "median step-length / heading error on the model's scans is 3.6 % / 0.31 deg (sequential 3.7 % / "
        "0.25), on the targets 2.7 % / 0.25 (2.9 % / 0.40), and a SLAM step makes one ICP call instead of "
        "three (docs/icp.md)")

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
    """The `gndnet` section of params.yaml.

    val_sequences: sequences of the set's train split held out as the validation block (the gamma-selection
                   stage scores gamma on them); neither variant trains on them.
    """

    dataset: str = "kitti"
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2], min_length=1)
    frame_step: int = Field(2, ge=1)
    val_sequences: list[str] = Field(default_factory=lambda: ["10"], min_length=1)
    grid: GndNetGridParams = GndNetGridParams()
    model: GndNetModelParams = GndNetModelParams()
    loss: GndNetLossParams = GndNetLossParams()
    selection: GndNetSelectionParams = GndNetSelectionParams()
    slam: GndNetSlamParams = GndNetSlamParams()
    training: TrainingParams = Field(default_factory=_default_training)

    @field_validator("dataset")
    @classmethod
    def _known_set(cls, value: str) -> str:
        if value not in SET_NAMES:
            raise PydanticCustomError("unknown_set", "unknown set '{value}' (known: {known})",
                                      {"value": value, "known": ", ".join(SET_NAMES)})
        return value

    _slam_epoch = field_validator("training")(require_slam_epoch)
