"""Parameters of the range-image autoencoder (AE_lidar, Caccia et al.): data, preprocessing, model, schedule.

The preprocessing, model sizes and SLAM branch are the `range_images` section, shared with DSLR
(`diffslam.experiments.range_images.config`); the form of the code is AE_lidar's own (`model`). Defaults are
the small CPU profile; the paper's scale is `training.epochs: 100+` (the SLAM loss every 10th epoch), full data
blocks and `model.arch: paper`.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from diffslam.config.base import Section
from diffslam.config.training import TrainingParams, require_slam_epoch
from diffslam.experiments.range_images.config import adam


class AEModelParams(Section):
    """AE_lidar's code. `paper`: Caccia's (B, range_images.model.latent) vector (`diffslam.models.autoencoder`,
    shared with DSLR). `feature_map`: the encoder's last map reduced to `code_channels` channels
    (`diffslam.models.feature_map_autoencoder`), whose reconstructions keep the scan's layout and motion; both use
    `range_images.model`'s widths, stages and norm."""

    arch: Literal["paper", "feature_map"] = Field("feature_map", description="the code: paper (Caccia's vector) "
                                                  "| feature_map")
    code_channels: int = Field(8, ge=1, description="channels of the feature-map code (feature_map only)")


class AEParams(Section):
    """The `ae` section of params.yaml (AE_lidar on the 64-beam set)."""

    dataset: str = "carla64"
    scans: Literal["dynamic", "static"] = Field("static", description="which scans the autoencoder reconstructs "
                                                 "(static: its SLAM loss's target trajectory follows the motion)")
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2])
    max_train_frames: int = Field(320, ge=1, description="frames in all, the first ones of each training block")
    max_eval_frames: int = Field(16, ge=1, description="first frames of each run for the Chamfer distance")
    model: AEModelParams = AEModelParams()
    training: TrainingParams = TrainingParams(
        epochs=80, warmup_epochs=67, slam_every=3, gamma="auto", batch_size=8,
        optimiser=adam(0.002).model_copy(update={"lr_step_epochs": 20, "lr_decay": 0.4}),
    )

    _slam_epoch = field_validator("training")(require_slam_epoch)
