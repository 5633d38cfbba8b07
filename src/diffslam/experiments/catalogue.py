"""The built-in experiments: importing this module registers GndNet, DSLR and AE_lidar, and the check of their
SLAM branches on their outputs (`slam_branch`, an evaluation only); a new experiment adds its `experiment`
module here."""

from diffslam.experiments.ae import experiment as ae
from diffslam.experiments.dslr import experiment as dslr
from diffslam.experiments.gndnet import experiment as gndnet
from diffslam.experiments.slam_branch import experiment as slam_branch

BUILT_IN = (gndnet.EXPERIMENT, dslr.EXPERIMENT, ae.EXPERIMENT, slam_branch.EXPERIMENT)
