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
    """AE_lidar's code: a feature map or Caccia's vector.

    `paper`: Caccia's (B, range_images.model.latent) vector (`diffslam.models.autoencoder`,
    shared with DSLR). `feature_map`: the encoder's last map reduced to `code_channels` channels
    (`diffslam.models.feature_map_autoencoder`), whose reconstructions keep the scan's layout and motion; both use
    `range_images.model`'s widths, stages and norm."""

    arch: Literal["paper", "feature_map"] = Field("feature_map", description="the code: feature_map "
                                                  "(code_channels x 5 x 32) | paper (Caccia's vector)")
    code_channels: int = Field(8, ge=1, description="channels of the feature-map code (feature_map only)")


class AEParams(Section):
    """AE_lidar, the range-image autoencoder of Caccia et al., on the 64-beam set."""

    dataset: str = Field("carla64", description="set under data.root")
    scans: Literal["dynamic", "static"] = Field("static", description="the scans it reconstructs (and its SLAM "
                                                 "loss compares with)")
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2], description="one run per seed and variant")
    max_train_frames: int = Field(320, ge=1, description="frames in all, the first ones of each training block")
    max_eval_frames: int = Field(16, ge=1, description="first frames of each run for the Chamfer distance")
    model: AEModelParams = AEModelParams()
    training: TrainingParams = Field(TrainingParams(
        epochs=80, warmup_epochs=67, slam_every=3, gamma="auto", batch_size=8,
        optimiser=adam(0.002).model_copy(update={"lr_step_epochs": 20, "lr_decay": 0.4}),
    ), description="4 SLAM epochs (70, 73, 76, 79), then a model-only one (the paper: SLAM every 10th epoch)")

    _slam_epoch = field_validator("training")(require_slam_epoch)
