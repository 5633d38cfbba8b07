"""What the range-image models (AE_lidar, DSLR) share: preprocessing, paired data, losses, training task."""
