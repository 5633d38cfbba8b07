"""LiDAR data: the synthetic benchmark, real-format loaders and the frame type they share."""
