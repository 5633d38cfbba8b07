"""Commands for training and evaluating DSLR and the LiDAR autoencoder, navigation with KISS-ICP, and their tables."""

from diffslam.cli.app import app  # noqa: F401
