"""DSLR (Kumar et al., AAAI 2021): dynamic-to-static translation of LiDAR range images.

Three modules: the autoencoder (`RangeAutoencoder`, trained on static and dynamic scans), the pair
discriminator on two concatenated latents (static-static pairs -> 1, static-dynamic pairs -> 0), and the
adversarial module: a dynamic-scan encoder (initialised from the autoencoder's encoder) trained so that the
frozen discriminator calls (static, encoded dynamic) pairs static-static, and so that the frozen decoder
turns its code into the paired static scan. `translate` is the whole model at test time.

`InpaintingDSLR` (`dslr.model.arch: inpaint`) keeps stages 1-2 (the autoencoder and the pair discriminator on its
latents) but replaces stage 3's dynamic encoder by a `MaskedInpainter`, whose output is the input where it
predicts static and its inpainting where it predicts dynamic; the adversarial module then judges the frozen
encoder's code of that composed output, i.e. of what was inpainted. `trainable` is stage 3's module either way.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from diffslam.models.autoencoder import RangeAutoencoder
from diffslam.models.inpainting import MaskedInpainter
from diffslam.models.params import DiscriminatorParams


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

    @property
    def trainable(self) -> nn.Module:
        """What stage 3 trains: the dynamic encoder."""
        return self.dynamic_encoder

    def start_adversarial(self) -> None:
        """Copy the trained autoencoder's encoder into the dynamic encoder (the start of stage 3)."""
        self.dynamic_encoder.load_state_dict(self.autoencoder.encoder.state_dict())

    def translate(self, dynamic: torch.Tensor) -> torch.Tensor:
        """(B, 2, H, W) dynamic polar images -> (B, 2, H, W) translated static images."""
        return self.autoencoder.decode(self.dynamic_encoder(dynamic))

    def translate_with_mask(self, dynamic: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`translate`'s output and the (B, H, W) pixels it rewrote: all of them (each is decoded from the code)."""
        out = self.translate(dynamic)
        return out, torch.ones(out[:, 0].shape, dtype=torch.bool, device=out.device)


class InpaintingDSLR(nn.Module):
    """The autoencoder and pair discriminator of stages 1-2, and stage 3's masked inpainting translator."""

    def __init__(self, autoencoder: RangeAutoencoder, discriminator: PairDiscriminator, translator: MaskedInpainter):
        super().__init__()
        self.autoencoder = autoencoder
        self.discriminator = discriminator
        self.translator = translator

    @property
    def trainable(self) -> nn.Module:
        """What stage 3 trains: the inpainting translator."""
        return self.translator

    def start_adversarial(self) -> None:
        """Nothing to copy: the translator starts from its own initialisation (it shares no layer with the
        autoencoder, whose skip-free code it would not use)."""

    def translate(self, dynamic: torch.Tensor) -> torch.Tensor:
        """(B, 2, H, W) dynamic polar images -> (B, 2, H, W) translations: the input where the mask head says
        static, the inpainting where it says dynamic."""
        return self.translator.translate(dynamic)

    def translate_with_mask(self, dynamic: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`translate`'s output and the (B, H, W) bool pixels the mask head rewrote (the rest are the input's)."""
        return self.translator.translate_with_mask(dynamic)
