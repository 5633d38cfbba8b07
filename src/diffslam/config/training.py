"""Training-schedule and optimiser parameters shared by every trained model (GndNet, DSLR, AE_lidar).

Each model's params section embeds one `TrainingParams` under its `training:` key, so that the trainer
(`diffslam.train`) reads the same fields whatever the model. The paper's schedule: `warmup_epochs`
epochs without the SLAM loss, then the SLAM loss `L = L_model + gamma * L_slam` on every
`slam_every`-th epoch (GndNet: 150 epochs, warm-up 15, k = 5, i.e. 27 SLAM epochs).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field
from pydantic_core import PydanticCustomError

from diffslam.config.base import Section


class OptimiserParams(Section):
    """The optimiser and its step-decay learning-rate schedule (GndNet's own: SGD 0.01, momentum 0.9,
    weight decay 5e-4, learning rate times 0.8 every 15 epochs)."""

    name: Literal["sgd", "adam"] = "sgd"
    lr: float = Field(0.01, gt=0)
    momentum: float = Field(0.9, ge=0, lt=1)
    weight_decay: float = Field(5e-4, ge=0)
    lr_step_epochs: int = Field(15, ge=1)
    lr_decay: float = Field(0.8, gt=0, le=1)
    grad_clip: float | None = Field(None, gt=0)


class TrainingParams(Section):
    """Epochs, the SLAM-loss schedule and its weight, batch size and optimiser."""

    epochs: int = Field(12, ge=1)
    warmup_epochs: int = Field(3, ge=0)
    slam_every: int = Field(3, ge=1)
    gamma: float = Field(1.0, ge=0)
    batch_size: int = Field(2, ge=1)
    optimiser: OptimiserParams = OptimiserParams()


def require_slam_epoch(training: TrainingParams) -> TrainingParams:
    """`training` unchanged; a validation error when its schedule has no SLAM epoch (warm-up as long as the run),
    for the sections whose "slam" variant is trained with it: that variant would train exactly as the baseline."""
    if training.warmup_epochs >= training.epochs:
        raise PydanticCustomError(
            "no_slam_epoch", "warmup_epochs ({warmup}) >= epochs ({epochs}): the slam variant would have no SLAM "
            "epoch and train exactly as the baseline; set warmup_epochs below epochs",
            {"warmup": training.warmup_epochs, "epochs": training.epochs})
    return training
