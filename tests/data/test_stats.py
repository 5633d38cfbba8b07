"""The ground figures of `diffslam.data.stats`: a plane has no residual about its fit, a bowl does, a constant
map is scored against the constant it is compared with, and sets combine RMS figures as RMS."""

import numpy as np

from diffslam.data.grid import GridSpec
from diffslam.data.stats import central_cells, elevation_figures, summarise

GRID = GridSpec()


def test_a_tilted_plane_is_a_plane_and_a_bowl_is_not():
    mask, x, y = central_cells(GRID)
    assert mask.sum() == 40 * 40
    plane = np.stack([-1.73 + 0.05 * x + 0.02 * k * y for k in range(3)]).astype(np.float32)
    f = elevation_figures(plane, GRID, constant=plane[0])
    assert f["elevation_plane_rms_m"] < 1e-5
    assert f["elevation_std_m"] > 0.5
    expected = np.sqrt(np.mean([(0.02 * k * y[mask]) ** 2 for k in range(3)]))
    np.testing.assert_allclose(f["elevation_constant_rms_m"], expected, rtol=1e-4)
    bowl = (-1.73 + 0.002 * (x**2 + y**2))[None].astype(np.float32)
    assert elevation_figures(bowl, GRID)["elevation_plane_rms_m"] > 0.1
    unknown = np.full((2, *GRID.shape), np.nan, np.float32)
    assert np.isnan(elevation_figures(unknown, GRID)["elevation_std_m"])


def test_summary_combines_rms_as_rms():
    seqs = {"a": {"frames": 1, "ground_share": 0.5, "static_share": 0.5, "dynamic_share": 0.0,
                  "hidden_static_share_mean": 0.0, "returns_per_frame": 10.0, "elevation_std_m": 1.0,
                  "elevation_plane_rms_m": 3.0, "elevation_constant_rms_m": 0.0},
            "b": {"frames": 3, "ground_share": 0.5, "static_share": 0.5, "dynamic_share": 0.0,
                  "hidden_static_share_mean": 0.0, "returns_per_frame": 10.0, "elevation_std_m": 2.0,
                  "elevation_plane_rms_m": 1.0, "elevation_constant_rms_m": 0.0}}
    s = summarise(seqs)
    np.testing.assert_allclose(s["elevation_std_m"], 1.75)
    np.testing.assert_allclose(s["elevation_plane_rms_m"], np.sqrt((9 + 3) / 4))
