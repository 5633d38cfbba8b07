"""Parameters of the synthetic benchmark and the real-data locations (the prepare stage)."""

from diffslam.config.base import Section


class DataParams(Section):
    """The `data` section of params.yaml."""
