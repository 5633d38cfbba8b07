"""Differentiable LiDAR odometry: SE(3) maps, point-to-plane ICP with soft Levenberg-Marquardt, the SLAM loss."""

from diffslam.slam import se3
from diffslam.slam.icp import IcpResult, icp
from diffslam.slam.loss import slam_loss
from diffslam.slam.odometry import odometry

__all__ = ["IcpResult", "icp", "odometry", "se3", "slam_loss"]
