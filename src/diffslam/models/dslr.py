"""DSLR (Kumar et al., AAAI 2021): dynamic-to-static translation of LiDAR range images.

Three modules: the autoencoder (`RangeAutoencoder`, trained on static and dynamic scans), the pair
discriminator on two concatenated latents (static-static pairs -> 1, static-dynamic pairs -> 0), and the
adversarial module: a dynamic-scan encoder (initialised from the autoencoder's encoder) trained so that the
frozen discriminator calls (static, encoded dynamic) pairs static-static, and so that the frozen decoder
turns its code into the paired static scan. `translate` is the whole model at test time.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from diffslam.experiments.dslr.config import DiscriminatorParams
from diffslam.models.autoencoder import RangeAutoencoder


class PairDiscriminator(nn.Module):
    """(B, latent) x (B, latent) -> (B,) logits that the pair is static-static."""

    def __init__(self, latent: int, params: DiscriminatorParams):
        super().__init__()
        layers: list[nn.Module] = []
        width = 2 * latent
        for _ in range(params.layers):
            layers += [nn.Linear(width, params.hidden), nn.LeakyReLU(0.2, inplace=True)]
            width = params.hidden
        layers.append(nn.Linear(width, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, first: torch.Tensor, second: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat((first, second), dim=1)).squeeze(1)


class DSLR(nn.Module):
    """The autoencoder, the pair discriminator and the dynamic-scan encoder of the adversarial stage."""

    def __init__(self, autoencoder: RangeAutoencoder, discriminator: PairDiscriminator):
        super().__init__()
        self.autoencoder = autoencoder
        self.discriminator = discriminator
        self.dynamic_encoder = copy.deepcopy(autoencoder.encoder)

    def start_adversarial(self) -> None:
        """Copy the trained autoencoder's encoder into the dynamic encoder (the start of stage 3)."""
        self.dynamic_encoder.load_state_dict(self.autoencoder.encoder.state_dict())

    def translate(self, dynamic: torch.Tensor) -> torch.Tensor:
        """(B, 2, H, W) dynamic polar images -> (B, 2, H, W) translated static images."""
        return self.autoencoder.decode(self.dynamic_encoder(dynamic))
