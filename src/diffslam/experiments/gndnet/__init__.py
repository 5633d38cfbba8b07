"""GndNet (Paigwar et al., IROS 2020) with and without the SLAM loss: Table 1."""
