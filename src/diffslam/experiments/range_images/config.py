"""Parameters shared by the range-image models (AE_lidar and DSLR, whose autoencoder is the same network).

Preprocessing of the scans (Caccia et al.), the autoencoder's sizes, the SLAM branch on range images, and the
Adam optimiser both use. The paper's scale is e.g. `model.base_channels: 64`, `model.latent: 160` (DSLR) or
128..512 (Caccia).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from diffslam.config.base import Section
from diffslam.config.training import OptimiserParams
from diffslam.models.params import ModelParams


class CropParams(Section):
    """Which part of a (H, W) range image a model sees (Caccia: rows 5:45, every 2nd column -> 40 x 256)."""

    row_start: int = Field(5, ge=0, description="first row kept")
    row_stop: int = Field(45, gt=0, description="row after the last one kept")
    column_step: int = Field(2, ge=1, description="every n-th column kept")

    @model_validator(mode="after")
    def _rows_ordered(self) -> CropParams:
        if self.row_stop <= self.row_start:
            raise ValueError(f"row_stop ({self.row_stop}) must exceed row_start ({self.row_start})")
        return self


class PreprocessParams(Section):
    """Caccia's preprocessing of xyz range images into scaled polar (d, z) images."""

    crop: dict[str, CropParams] = Field(
        default_factory=lambda: {"carla64": CropParams(), "kitti": CropParams(),
                                 "ard16": CropParams(row_start=0, row_stop=16)},
        description="crop per dataset name",
    )
    min_planar_radius_m: float = Field(2.65, ge=0, description="drop returns nearer than this (Caccia: 7 m^2)")
    max_range_m: float = Field(80.0, gt=0, description="clip planar distance and |z| to this before scaling")
    fill_holes: bool = Field(True, description="copy each row's nearest return into its pixels without one")


class SlamBranchParams(Section):
    """The SLAM branch: windows of contiguous scans, and its own ICP association.

    How model outputs enter `slam_loss` on SLAM epochs: the epoch's batches are non-overlapping windows of
    `window` contiguous scans covering the training frames (in shuffled order), `windows_per_batch` windows per
    batch; L_model is computed over all their frames, L_slam over the first `slam_windows_per_batch` windows
    of each batch at every `pixel_stride`-th row and column (the cost of L_slam grows with windows x pixels)."""

    window: int = Field(3, ge=2, description="contiguous scans per SLAM window")
    windows_per_batch: int = Field(8, ge=1, description="windows a batch")
    slam_windows_per_batch: int | None = Field(1, ge=1, description="L_slam over this many of a batch's windows "
                                               "(a fresh random subset; null: all)")
    max_windows_per_epoch: int | None = Field(None, ge=1, description="cap on the windows of a SLAM epoch (null: "
                                              "all, every frame as a baseline epoch)")
    pixel_stride: int = Field(1, ge=1, description="the SLAM loss uses every n-th row and column of the range "
                              "image")
    association: Literal["projective", "nearest"] = Field(
        "projective", description="replaces slam.icp.association for the branch: projective (on the range grid) "
        "| nearest")
    pairs: Literal["sequential", "batched"] = Field(
        "batched", description="replaces slam.icp.pairs for the branch: batched (one ICP call a batch) | sequential")

    def icp_overrides(self) -> dict[str, object]:
        """The `slam.icp` keys the range images' branch sets (`diffslam.experiments.common.icp.branch_slam_params`)."""
        return {"association": self.association, "pairs": self.pairs}


class AugmentParams(Section):
    """Training-time augmentation of baseline batches, both variants alike.

    `diffslam.experiments.range_images.augment`; chosen on the validation block (CARLA-64 run 08, AE_lidar seeds
    0 and 1; docs/parameters.md)."""

    mirror: bool = Field(True, description="mirror each frame left to right with probability 1/2")
    max_shift_columns: int = Field(8, ge=0, description="turn each frame by a uniform circular shift of at most "
                                   "this many columns (0: none)")


def adam(lr: float = 1e-3) -> OptimiserParams:
    """Adam without weight decay or step decay (DCGAN-style autoencoders)."""
    return OptimiserParams(name="adam", lr=lr, momentum=0.0, weight_decay=0.0, lr_step_epochs=1000, lr_decay=1.0)


class RangeImageParams(Section):
    """What AE_lidar and DSLR share: preprocessing, autoencoder sizes, SLAM branch, augmentation.

    Their autoencoder is the same network on the same preprocessing, and their SLAM branches draw windows alike
    (AE_lidar's code: `ae.model`)."""

    preprocess: PreprocessParams = Field(PreprocessParams(), description="Caccia's: rows 5:45, every 2nd column "
                                         "-> 40 x 256; ARD-16: 16 x 512")
    model: ModelParams = Field(ModelParams(), description="DSLR's own: base 64, latent 160; Caccia: base 64, latent "
                               "128-512")
    reconstruction_loss: Literal["l1", "l2"] = Field(
        "l1", description="the autoencoders' error on polar images: l1 (mean absolute: Caccia's, DSLR's) | l2 "
        "(mean squared)")
    slam: SlamBranchParams = SlamBranchParams()
    augment: AugmentParams = AugmentParams()
