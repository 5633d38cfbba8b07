"""Parameters of navigation on translated scans with KISS-ICP (Table 3)."""

from diffslam.config.base import Section


class NavigationParams(Section):
    """The `navigation` section of params.yaml."""
