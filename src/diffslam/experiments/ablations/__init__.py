"""The ablations of the SLAM loss: one factor at a time around the defaults, on GndNet (`diffslam ablate`)."""
