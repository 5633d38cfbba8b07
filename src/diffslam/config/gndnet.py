"""Parameters of GndNet: grid, model widths, loss and training schedule."""

from diffslam.config.base import Section


class GndNetParams(Section):
    """The `gndnet` section of params.yaml."""
