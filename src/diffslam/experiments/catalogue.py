"""The built-in experiments: importing this module registers GndNet, DSLR and AE_lidar (a new experiment adds
its `experiment` module here)."""

from diffslam.experiments.ae import experiment as ae
from diffslam.experiments.dslr import experiment as dslr
from diffslam.experiments.gndnet import experiment as gndnet

BUILT_IN = (gndnet.EXPERIMENT, dslr.EXPERIMENT, ae.EXPERIMENT)
