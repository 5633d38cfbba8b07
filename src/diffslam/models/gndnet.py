"""GndNet (Paigwar et al., IROS 2020): ground elevation of every bird's-eye cell from a LiDAR scan.

Pillar feature net -> pseudo-image (B, C, nx, ny) -> SegNet-like encoder-decoder (per stage two
conv3x3-BN-ReLU and a 2x2 max-pool; the decoder max-unpools with the pooling indices and mirrors the
convolutions) -> a 1x1 convolution to one channel: the elevation (B, nx, ny) in metres, sensor frame.
"""

from __future__ import annotations

import torch
from torch import nn

from diffslam.models.params import GndNetModelParams
from diffslam.models.pillars import PillarFeatureNet, PillarInput


def _conv_block(c_in: int, c_out: int) -> nn.Sequential:
    """Two conv3x3-BN-ReLU layers."""
    layers: list[nn.Module] = []
    for c in (c_in, c_out):
        layers += [nn.Conv2d(c, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out), nn.ReLU(inplace=True)]
    return nn.Sequential(*layers)


class SegNet(nn.Module):
    """Encoder-decoder with pooling indices; any input size (odd sizes are restored by the unpooling)."""

    def __init__(self, c_in: int, widths: list[int]):
        super().__init__()
        chans = [c_in, *widths]
        self.down = nn.ModuleList(_conv_block(chans[i], chans[i + 1]) for i in range(len(widths)))
        self.up = nn.ModuleList(_conv_block(chans[i + 1], chans[i]) for i in reversed(range(len(widths))))
        self.pool = nn.MaxPool2d(2, return_indices=True)
        self.unpool = nn.MaxUnpool2d(2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        stack = []
        for block in self.down:
            x = block(x)
            size = x.shape[-2:]
            x, idx = self.pool(x)
            stack.append((idx, size))
        for block in self.up:
            idx, size = stack.pop()
            x = block(self.unpool(x, idx, output_size=size))
        return x


class GndNet(nn.Module):
    """Pillars -> SegNet -> elevation map."""

    def __init__(self, config: GndNetModelParams):
        super().__init__()
        self.pillars = PillarFeatureNet(config.pillar_channels)
        self.segnet = SegNet(config.pillar_channels, list(config.widths))
        self.head = nn.Conv2d(config.pillar_channels, 1, 1)

    def forward(self, batch: PillarInput) -> torch.Tensor:
        """`PillarInput` of B scans -> (B, nx, ny) elevation in metres."""
        return self.head(self.segnet(self.pillars(batch)))[:, 0]
