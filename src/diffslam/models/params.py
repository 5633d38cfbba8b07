"""The models' sizes: the hyperparameters each network is built from (widths, channels, latent size), as the
params sections of the experiments that train them hold them (`gndnet.model`, `range_images.model`,
`dslr.discriminator`).

They live with the models, not with the experiments, so that a model is built from its own schema and imports
nothing from the experiments; pydantic only, so reading params.yaml imports no torch.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from diffslam.config.base import Section


class GndNetModelParams(Section):
    """Widths: pillar feature channels and the output channels of each encoder stage (the decoder mirrors them)."""

    pillar_channels: int = Field(16, ge=1, description="feature channels of a pillar")
    widths: list[int] = Field(default_factory=lambda: [16, 32], min_length=1,
                              description="output channels of each encoder stage (the decoder mirrors them)")


class ModelParams(Section):
    """Strided-conv encoder / transposed-conv decoder sizes (DCGAN-like, as Caccia and DSLR)."""

    base_channels: int = Field(16, ge=1, description="channels of the first conv; doubled per stride-2 stage")
    stages: int = Field(3, ge=1, description="number of stride-2 conv stages (rows and columns must divide 2^stages)")
    latent: int = Field(128, ge=1, description="size of the 1 x 1 latent code (Caccia: 128-512, DSLR: 160)")
    norm: Literal["batch", "group"] = Field(
        "batch", description="after the inner (transposed) convs: batch (BatchNorm: Caccia's, DCGAN's) | group "
                             "(GroupNorm)")
    norm_groups: int = Field(8, ge=1, description="GroupNorm's groups (the largest divisor of a layer's channels "
                                                   "up to this)")


class DiscriminatorParams(Section):
    """The pair discriminator: an MLP on two concatenated latents."""

    hidden: int = Field(64, ge=1, description="width of each hidden layer")
    layers: int = Field(2, ge=1, description="hidden layers")
