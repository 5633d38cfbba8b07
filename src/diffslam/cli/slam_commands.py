"""Commands for odometry on the user's own scans: register, odometry, traj-metrics, chamfer."""

from diffslam.cli.app import app  # noqa: F401
