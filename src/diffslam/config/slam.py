"""Parameters of the differentiable ICP (soft Levenberg-Marquardt) and the SLAM loss."""

from diffslam.config.base import Section


class SlamParams(Section):
    """The `slam` section of params.yaml."""
