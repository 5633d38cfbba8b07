"""Training-schedule and optimiser parameters shared by every trained model (GndNet, DSLR, AE_lidar).

Each model's params section embeds one `TrainingParams` under its `training:` key, so that the trainer
(`diffslam.train`) reads the same fields whatever the model. The paper's schedule: `warmup_epochs`
epochs without the SLAM loss, then the SLAM loss `L = L_model + gamma * L_slam` on every
`slam_every`-th epoch (GndNet: 150 epochs, warm-up 15, k = 5, i.e. 27 SLAM epochs).

`gamma: auto` takes the weight that the model's gamma-selection stage chose on the validation block
(`metrics/gamma/<model>.json`, see `diffslam.train.gamma`); a number overrides it. `slam_gradient` says how
the SLAM term's gradient joins the model term's (`diffslam.train.slam_gradient`): the plain sum of the paper
(the default: one backward pass, so a SLAM step costs about one model step plus the odometry), a cap on its
norm relative to the model gradient's, or a fixed norm ratio (both take the two gradients apart, a second
backward pass through the whole network).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator
from pydantic_core import PydanticCustomError

from diffslam.config.base import Section


class OptimiserParams(Section):
    """The optimiser and its step-decay learning-rate schedule.

    The defaults are GndNet's own: SGD 0.01, momentum 0.9, weight decay 5e-4, learning rate times 0.8 every
    15 epochs."""

    name: Literal["sgd", "adam"] = Field("sgd", description="sgd | adam")
    lr: float = Field(0.01, gt=0, description="initial learning rate")
    momentum: float = Field(0.9, ge=0, lt=1, description="SGD's momentum")
    weight_decay: float = Field(5e-4, ge=0, description="L2 weight decay")
    lr_step_epochs: int = Field(15, ge=1, description="epochs between learning-rate steps")
    lr_decay: float = Field(0.8, gt=0, le=1, description="factor of each learning-rate step")
    grad_clip: float | None = Field(None, gt=0, description="clip the gradient's norm to this (null: no clipping)")


class TrainingParams(Section):
    """Epochs, the SLAM-loss schedule and its weight, batch size and optimiser.

    gamma:          the SLAM term's weight, or "auto" (the chosen value of the gamma-selection stage).
    gamma_grid:     the weights that stage tries on the validation block. On AE_lidar the SLAM gradient is
                    100-300 x the model gradient, so gradient parity is near gamma = 0.003 there (GndNet and DSLR:
                    2-3 x, parity near 0.4); 1 (the authors' value) stays in the grid for comparison.
    slam_gradient:  "sum" (L_model + gamma * L_slam, one backward), "cap" (gamma * g_slam, its norm capped at
                    slam_grad_ratio * |g_model|) or "balance" (g_slam rescaled to gamma * slam_grad_ratio *
                    |g_model|); "cap" and "balance" take the two gradients separately on SLAM batches.
    slam_grad_ratio: the cap (or the ratio for "balance") of |SLAM gradient| / |model gradient|.
    """

    epochs: int = Field(12, ge=1, description="epochs in all (the last one model-only)")
    warmup_epochs: int = Field(3, ge=0, description="epochs without the SLAM loss before the first SLAM epoch")
    slam_every: int = Field(3, ge=1, description="k: after the warm-up, the SLAM loss on every k-th epoch")
    gamma: float | Literal["auto"] = Field(1.0, description="the SLAM term's weight, or auto: the gamma-selection "
                                           "stage's choice (metrics/gamma/<model>.json)")
    gamma_grid: list[float] = Field(default_factory=lambda: [0.0001, 0.001, 0.01, 1.0], min_length=1,
                                    description="tried by the gamma-selection stage when gamma is auto")
    slam_gradient: Literal["sum", "cap", "balance"] = Field(
        "sum", description="sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance")
    slam_grad_ratio: float = Field(1.0, gt=0, description="the ratio of cap and balance: |g_slam| / |g_model|")
    batch_size: int = Field(2, ge=1, description="scans a batch (per process)")
    optimiser: OptimiserParams = OptimiserParams()

    @field_validator("gamma")
    @classmethod
    def _non_negative_gamma(cls, value: float | str) -> float | str:
        if not isinstance(value, str) and value < 0:
            raise ValueError("gamma must be >= 0 or 'auto'")
        return value

    @field_validator("gamma_grid")
    @classmethod
    def _non_negative_grid(cls, value: list[float]) -> list[float]:
        if any(g < 0 for g in value):
            raise ValueError("gamma_grid values must be >= 0")
        return value


class PretrainingParams(Section):
    """A training stage without the SLAM loss: epochs, batch size and optimiser only (DSLR's stages 1 and 2)."""

    epochs: int = Field(4, ge=1, description="epochs in all")
    batch_size: int = Field(8, ge=1, description="scans a batch (per process)")
    optimiser: OptimiserParams = OptimiserParams()

    def schedule(self) -> TrainingParams:
        """The trainer's schedule of this stage: every epoch a warm-up epoch, so L_slam never enters."""
        return TrainingParams(epochs=self.epochs, warmup_epochs=self.epochs, slam_every=1, gamma=0.0,
                              batch_size=self.batch_size, optimiser=self.optimiser)


def require_slam_epoch(training: TrainingParams) -> TrainingParams:
    """`training` unchanged; a validation error when its schedule has no SLAM epoch before the last epoch (the
    trainer drops a SLAM epoch that falls on the final epoch, see `diffslam.train.schedule`),
    for the sections whose "slam" variant is trained with it: that variant would train exactly as the baseline."""
    if training.warmup_epochs + training.slam_every >= training.epochs:
        raise PydanticCustomError(
            "no_slam_epoch", "warmup_epochs ({warmup}) + slam_every ({every}) >= epochs ({epochs}): the slam variant "
            "would have no SLAM epoch before its final, model-only epoch and train exactly as the baseline; "
            "set warmup_epochs + slam_every below epochs",
            {"warmup": training.warmup_epochs, "every": training.slam_every, "epochs": training.epochs})
    return training
