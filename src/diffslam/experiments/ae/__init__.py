"""AE_lidar (Caccia et al.), the range-image autoencoder, with and without the SLAM loss: Tables 4, A2."""
