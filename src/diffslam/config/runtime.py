"""Parameters of where and how to run: device, number of processes, threads."""

from diffslam.config.base import Section


class RuntimeParams(Section):
    """The `runtime` section of params.yaml."""
