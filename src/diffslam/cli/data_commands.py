"""Commands for building and inspecting the benchmark (prepare)."""

from diffslam.cli.app import app  # noqa: F401
