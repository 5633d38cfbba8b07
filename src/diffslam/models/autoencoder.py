"""AE_lidar (Caccia et al., IROS 2019): a DCGAN-like autoencoder on 2-channel polar range images.

Encoder: `stages` strided convs (kernel 4, stride 2, padding 1; channels base, 2*base, 4*base, ...; LeakyReLU 0.2,
a norm after the first), then one conv whose kernel covers the remaining map -> a (B, latent) code.
Decoder: the mirror image with transposed convs and a Tanh on the 2 output channels (d, z), which lie in
[-1, 1] after scaling by the dataset's global maximum. DSLR uses the same network as its autoencoder.

The norm is Caccia's BatchNorm (`model.norm: batch`, the default) or GroupNorm (`group`, each scan normalised by
its own statistics). On the validation block (CARLA-64 run 08) GroupNorm lowered the Chamfer distance (AE_lidar
seeds 0 / 1: 4.95 / 5.01 -> 4.61 / 4.08; DSLR seed 0: 7.41 -> 6.42) but its outputs carry the motion worse: the
SLAM branch's median heading error on them rose from 0.36 to 0.53 deg (AE_lidar) and 0.48 to 0.70 deg (DSLR),
past the 0.5 deg the branch must meet, so BatchNorm stays the default.

The map-covering conv and its transposed mirror are computed as dense layers on the flattened map: the same
function and parameters (a conv whose kernel is the whole input is a matrix product), about 3x faster on CPU
than the convolution kernels, whose backward pass took a third of a training step.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from diffslam.errors import ParamsError
from diffslam.models.params import ModelParams


def _norm(channels: int, params: ModelParams) -> nn.Module:
    """The normalisation after an inner conv of `channels` outputs."""
    if params.norm == "batch":
        return nn.BatchNorm2d(channels)
    return nn.GroupNorm(math.gcd(params.norm_groups, channels), channels)


def _bottleneck_size(height: int, width: int, stages: int) -> tuple[int, int]:
    """(h, w) of the feature map after `stages` stride-2 convs; both sides must divide by 2^stages."""
    factor = 2**stages
    if height % factor or width % factor:
        raise ParamsError(f"range image {height} x {width} does not divide by 2^{stages} = {factor}: "
                          "change the crop or model.stages")
    return height // factor, width // factor


def encoder_stack(params: ModelParams, in_channels: int) -> tuple[list[nn.Module], int]:
    """The encoder's `stages` stride-2 4 x 4 convs (base_channels doubled per stage, normalised after the first,
    LeakyReLU 0.2) from `in_channels`: (the layers, the channels of the last map)."""
    layers: list[nn.Module] = []
    channels = in_channels
    for i in range(params.stages):
        out = params.base_channels * 2**i
        layers.append(nn.Conv2d(channels, out, 4, stride=2, padding=1, bias=i == 0))
        if i > 0:
            layers.append(_norm(out, params))
        layers.append(nn.LeakyReLU(0.2, inplace=True))
        channels = out
    return layers, channels


def decoder_stack(params: ModelParams, out_channels: int) -> list[nn.Module]:
    """The mirror of `encoder_stack`: `stages` stride-2 4 x 4 transposed convs from the last map's channels
    down to `out_channels`, normalised and ReLU between, Tanh at the end (outputs in [-1, 1])."""
    layers: list[nn.Module] = []
    channels = params.base_channels * 2 ** (params.stages - 1)
    for i in reversed(range(params.stages)):
        last = i == 0
        out = out_channels if last else params.base_channels * 2 ** (i - 1)
        layers.append(nn.ConvTranspose2d(channels, out, 4, stride=2, padding=1, bias=last))
        layers += [nn.Tanh()] if last else [_norm(out, params), nn.ReLU(inplace=True)]
        channels = out
    return layers


class RangeEncoder(nn.Module):
    """(B, 2, H, W) polar range images -> (B, latent) codes."""

    def __init__(self, height: int, width: int, params: ModelParams, in_channels: int = 2):
        super().__init__()
        bh, bw = _bottleneck_size(height, width, params.stages)
        layers, channels = encoder_stack(params, in_channels)
        self.net = nn.Sequential(*layers)
        self.to_code = nn.Linear(channels * bh * bw, params.latent)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.to_code(self.net(images).flatten(1))


class RangeDecoder(nn.Module):
    """(B, latent) codes -> (B, 2, H, W) polar range images in [-1, 1]."""

    def __init__(self, height: int, width: int, params: ModelParams, out_channels: int = 2):
        super().__init__()
        bh, bw = _bottleneck_size(height, width, params.stages)
        channels = params.base_channels * 2 ** (params.stages - 1)
        self.map_shape = (channels, bh, bw)
        self.from_code = nn.Linear(params.latent, channels * bh * bw, bias=False)
        self.net = nn.Sequential(_norm(channels, params), nn.ReLU(inplace=True), *decoder_stack(params, out_channels))
        self.latent = params.latent

    def forward(self, codes: torch.Tensor) -> torch.Tensor:
        return self.net(self.from_code(codes).view(-1, *self.map_shape))


class RangeAutoencoder(nn.Module):
    """AE_lidar: `encode`, `decode`, and `forward` = decode(encode(x)); (B, 2, H, W) -> (B, 2, H, W)."""

    def __init__(self, height: int, width: int, params: ModelParams):
        super().__init__()
        self.encoder = RangeEncoder(height, width, params)
        self.decoder = RangeDecoder(height, width, params)

    def encode(self, images: torch.Tensor) -> torch.Tensor:
        return self.encoder(images)

    def decode(self, codes: torch.Tensor) -> torch.Tensor:
        return self.decoder(codes)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder(images))
