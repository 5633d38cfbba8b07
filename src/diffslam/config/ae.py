"""Parameters of the range-image autoencoder (AE_lidar): model sizes and training schedule."""

from diffslam.config.base import Section


class AEParams(Section):
    """The `ae` section of params.yaml."""
