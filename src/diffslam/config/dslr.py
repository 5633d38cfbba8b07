"""Parameters of DSLR: model sizes and the three training stages."""

from diffslam.config.base import Section


class DSLRParams(Section):
    """The `dslr` section of params.yaml."""
