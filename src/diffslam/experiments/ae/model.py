"""AE_lidar's network from its sections: Caccia's vector code or the feature-map code (`ae.model.arch`).

Both take their widths, stages and norm from `range_images.model`; the paper's code is its `latent`-vector, the
feature map's `ae.model.code_channels` x (H / 2^stages) x (W / 2^stages) values. `code_values` is the size the
`pooled_code` reference pools each image to, so that the reference is a trivial code of the model's own size.
"""

from __future__ import annotations

import math

from torch import nn

from diffslam.experiments.ae.config import AEModelParams
from diffslam.experiments.range_images.config import ModelParams
from diffslam.models.autoencoder import RangeAutoencoder
from diffslam.models.feature_map_autoencoder import FeatureMapAutoencoder, code_shape


def build_autoencoder(height: int, width: int, sizes: ModelParams, code: AEModelParams) -> nn.Module:
    """An untrained AE_lidar for (`height`, `width`) range images: `sizes` is `range_images.model`, `code`
    `ae.model`."""
    if code.arch == "paper":
        return RangeAutoencoder(height, width, sizes)
    return FeatureMapAutoencoder(height, width, sizes, code.code_channels)


def code_values(height: int, width: int, sizes: ModelParams, code: AEModelParams) -> int:
    """The number of values in one image's code."""
    if code.arch == "paper":
        return sizes.latent
    return math.prod(code_shape(height, width, sizes, code.code_channels))
