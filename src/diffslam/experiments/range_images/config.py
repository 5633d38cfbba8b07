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

    row_start: int = Field(5, ge=0)
    row_stop: int = Field(45, gt=0)
    column_step: int = Field(2, ge=1)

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
    fill_holes: bool = True


class SlamBranchParams(Section):
    """How model outputs enter `slam_loss` on SLAM epochs: the epoch's batches are non-overlapping windows of
    `window` contiguous scans covering the training frames (in shuffled order), `windows_per_batch` windows per
    batch; L_model is computed over all their frames, L_slam over the first `slam_windows_per_batch` windows
    of each batch at every `pixel_stride`-th row and column (the cost of L_slam grows with windows x pixels)."""

    window: int = Field(3, ge=2, description="contiguous scans per SLAM window")
    windows_per_batch: int = Field(8, ge=1)
    slam_windows_per_batch: int | None = Field(1, ge=1, description="L_slam over this many of a batch's windows "
                                               "(a fresh random subset each epoch; None: all), L_model over all")
    max_windows_per_epoch: int | None = Field(None, ge=1, description="cap on the windows of a SLAM epoch "
                                              "(None: all, so a SLAM epoch visits every frame as a baseline one)")
    pixel_stride: int = Field(1, ge=1, description="use every n-th row and column of the range image in the SLAM "
                              "loss. 1 by default: on carla64 static crops (40 x 256, consecutive scans ~1.2 m "
                              "apart) projective ICP lands a median 1.1 cm (max 2.6 cm) from the true motion at "
                              "stride 1, but up to 1.2 m off at stride 2 or 4, which makes L_slam noise")
    association: Literal["projective", "nearest"] = Field(
        "projective", description="ICP correspondences of the SLAM branch (replaces slam.icp.association when a "
        "range-image task is built): "
        "'projective' on the range grid (the decoded images are organised) or KD-tree 'nearest'")
    pairs: Literal["sequential", "batched"] = Field(
        "batched", description="replaces slam.icp.pairs for the branch: 'batched' registers all pairs of the "
        "SLAM windows in one ICP call from the identity, 'sequential' one call per step from the previous "
        "step's motion. Default batched: on the validation block (CARLA-64 run 08, benchmarks/studies/"
        "bench_slam_branch_choices.py) it is as accurate on the baselines' outputs (AE 12.1 % / 0.35 deg, "
        "DSLR 10.6 % / 0.48 deg; sequential 12.3 % / 0.36, 10.5 % / 0.48) and halves the ICP calls; its SLAM-loss "
        "gradient differs from sequential's less than 10 iterations' does from 20's (GndNet's branch measured the "
        "same on its validation sequence: gndnet.slam.pairs)")

    def icp_overrides(self) -> dict[str, object]:
        """The `slam.icp` keys the range images' branch sets (`diffslam.experiments.common.icp.branch_slam_params`)."""
        return {"association": self.association, "pairs": self.pairs}


class AugmentParams(Section):
    """Training-time augmentation of baseline batches (`diffslam.experiments.range_images.augment`), both variants
    alike. Chosen on the validation block (CARLA-64 run 08, AE_lidar seeds 0 and 1; see params.yaml)."""

    mirror: bool = Field(True, description="mirror each frame left to right with probability 1/2")
    max_shift_columns: int = Field(8, ge=0, description="turn each frame by a uniform circular shift of at most "
                                   "this many columns (8 of CARLA-64's 256: +-11 degrees of yaw; of ARD-16's 512: "
                                   "+-5.6); 0: none")


def adam(lr: float = 1e-3) -> OptimiserParams:
    """Adam without weight decay or step decay (DCGAN-style autoencoders)."""
    return OptimiserParams(name="adam", lr=lr, momentum=0.0, weight_decay=0.0, lr_step_epochs=1000, lr_decay=1.0)


class RangeImageParams(Section):
    """The `range_images` section of params.yaml: what AE_lidar and DSLR share (their autoencoder is the same
    network on the same preprocessing, and their SLAM branches draw windows alike)."""

    preprocess: PreprocessParams = PreprocessParams()
    model: ModelParams = ModelParams()
    reconstruction_loss: Literal["l1", "l2"] = Field(
        "l1", description="the autoencoders' reconstruction error on polar images: 'l1' the mean absolute error "
        "(Caccia's and DSLR's), 'l2' the mean squared error, which the squared distances of the Chamfer metric "
        "reward. On the validation block (CARLA-64 run 08, seed 0) l2 lowers the Chamfer distance (AE_lidar 3.56 "
        "against 4.95, DSLR 6.56 against 7.41) but blurs the structure the SLAM branch registers: its odometry on "
        "AE_lidar's outputs misses the step length by a median 89.8 % (l1: 12.1 %), so l1 stays")
    slam: SlamBranchParams = SlamBranchParams()
    augment: AugmentParams = AugmentParams()
