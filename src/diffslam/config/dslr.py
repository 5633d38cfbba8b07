"""Parameters of DSLR (Kumar et al., AAAI 2021): model sizes and its three training stages.

Stage 1 (`autoencoder`) trains the autoencoder on static and dynamic scans, stage 2 (`discriminator`) the pair
discriminator on its latents, stage 3 (`training`, the adversarial stage) the dynamic-scan encoder; the SLAM
loss enters only there (warm-up, every k-th epoch, gamma). The paper: 50 adversarial epochs, warm-up 15,
k = 5 (7 SLAM epochs), latent 160, 64 base channels.
"""

from __future__ import annotations

from pydantic import Field

from diffslam.config.ae import ModelParams, PreprocessParams, SlamBranchParams, adam
from diffslam.config.base import Section
from diffslam.config.training import OptimiserParams, TrainingParams


class DiscriminatorParams(Section):
    """The pair discriminator: an MLP on two concatenated latents."""

    hidden: int = Field(64, ge=1)
    layers: int = Field(2, ge=1)


def _stage(epochs: int, optimiser: OptimiserParams | None = None) -> TrainingParams:
    """A stage without the SLAM loss (stages 1 and 2); Adam 1e-3 without decay unless `optimiser` is given."""
    return TrainingParams(epochs=epochs, warmup_epochs=epochs, slam_every=1, gamma=0.0, batch_size=8,
                          optimiser=optimiser or adam())


class DSLRParams(Section):
    """The `dslr` section of params.yaml."""

    datasets: list[str] = Field(default_factory=lambda: ["carla64", "ard16", "kitti"])
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2])
    max_train_frames: int = Field(256, ge=1, description="frames in all, the first ones of each training sequence")
    max_eval_frames: int = Field(16, ge=1, description="first frames of each test run for the Chamfer distance")
    adversarial_weight: float = Field(0.01, ge=0, description="weight of the adversarial BCE beside the L1 to static")
    preprocess: PreprocessParams = PreprocessParams()
    model: ModelParams = ModelParams()
    discriminator: DiscriminatorParams = DiscriminatorParams()
    autoencoder: TrainingParams = _stage(16, adam(0.002).model_copy(update={"lr_step_epochs": 6, "lr_decay": 0.4}))
    pair_discriminator: TrainingParams = _stage(10)
    training: TrainingParams = TrainingParams(epochs=8, warmup_epochs=2, slam_every=2, gamma=1.0, batch_size=8,
                                              optimiser=adam().model_copy(update={"lr_step_epochs": 4,
                                                                                  "lr_decay": 0.5}))
    slam: SlamBranchParams = SlamBranchParams()
