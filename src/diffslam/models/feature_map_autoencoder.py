"""AE_lidar with a feature-map code: the range-image autoencoder whose code keeps the scan's layout.

Caccia's autoencoder (`diffslam.models.autoencoder`, `ae.model.arch: paper`) ends its encoder with a conv whose
kernel covers the whole map, so the code is a (B, latent) vector that the decoder must spread back over every
pixel. Here the encoder's last map (`stages` stride-2 convs, the same layers and sizes) is reduced by a 1 x 1
conv to `code_channels` channels, and that (B, code_channels, H / 2^stages, W / 2^stages) map is the code; the
decoder lifts it back with a 1 x 1 conv and mirrors the encoder with transposed convs and a Tanh on the 2
output channels (d, z) in [-1, 1].

Why: the vector code reconstructs a blur that moves less than the scene. On the validation block (CARLA-64
run 08, static scans, seed 0, the default schedule) the SLAM branch's odometry on the reconstructions missed
the motion by 84 % (median step length; heading 1.33 deg), Chamfer 6.22, with the vector code of 128 values;
with a feature-map code of 8 x 5 x 32 = 1,280 values by 24 % (0.88 deg), Chamfer 2.45 (docs/ae_code.md). A
code of a sixteenth of the image's values is still a bottleneck: the tables' `pooled_code` reference pools each
image to as many values as the code (3.55 on run 08 at 1,280 values).
"""

from __future__ import annotations

from torch import nn

from diffslam.models.autoencoder import _bottleneck_size, _norm, decoder_stack, encoder_stack
from diffslam.models.params import ModelParams


def code_shape(height: int, width: int, params: ModelParams, code_channels: int) -> tuple[int, int, int]:
    """(code_channels, h, w) of the code of an (H, W) = (`height`, `width`) range image."""
    return (code_channels, *_bottleneck_size(height, width, params.stages))


class FeatureMapAutoencoder(nn.Module):
    """(B, 2, H, W) polar range images -> (B, code_channels, H / 2^s, W / 2^s) codes -> (B, 2, H, W) in [-1, 1];
    `encode`, `decode`, and `forward` = decode(encode(x)), as `RangeAutoencoder`."""

    def __init__(self, height: int, width: int, params: ModelParams, code_channels: int, channels: int = 2):
        super().__init__()
        _bottleneck_size(height, width, params.stages)
        encoder, map_channels = encoder_stack(params, channels)
        self.encoder = nn.Sequential(*encoder, nn.Conv2d(map_channels, code_channels, 1))
        self.decoder = nn.Sequential(nn.Conv2d(code_channels, map_channels, 1, bias=False), _norm(map_channels, params),
                                     nn.ReLU(inplace=True), *decoder_stack(params, channels))

    def encode(self, images):
        return self.encoder(images)

    def decode(self, codes):
        return self.decoder(codes)

    def forward(self, images):
        return self.decoder(self.encoder(images))
