"""The experiments: one package per model trained with the SLAM loss (GndNet, DSLR, AE_lidar).

Each experiment package holds its parameters (`config.py`), its training task, its train / evaluate / table
functions and its command-line entry (`experiment.py`, which registers it in `diffslam.experiments.common.registry`).
`range_images` holds what AE_lidar and DSLR share. The core (`slam`, `data`, `train`, `metrics`, `reports`)
imports nothing from here.
"""
