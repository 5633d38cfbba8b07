"""The SLAM branch on trained models' outputs: does the differentiable odometry that a model's SLAM
loss runs recover the true per-step motion from the model's outputs (AE_lidar's reconstructions, DSLR's
translations, GndNet's predicted non-ground points), as it does from their targets?

`outputs` builds a trained baseline run's output and target scan sequences exactly as its SLAM branch sees them
(points, weights, projection, the branch's resolved ICP parameters); `check` runs that odometry over them and
compares every step with the true relative pose; `figures` draws the result for the table reports;
`experiment` registers `diffslam evaluate slam-branch`.
"""
