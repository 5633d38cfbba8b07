"""Commands for training and evaluating the models, and writing the tables."""

from diffslam.cli.app import app  # noqa: F401
