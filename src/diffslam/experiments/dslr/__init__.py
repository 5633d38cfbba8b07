"""DSLR (Kumar et al., AAAI 2021) with and without the SLAM loss: Tables 2, 3, A1."""
