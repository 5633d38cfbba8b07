"""Which pixels become navigation points: real returns only, never the hole fill's copies of a row's nearest
return (pixels without a return, returns nearer than `min_planar_radius_m`); a translation adds the pixels its
mask rewrote."""

from __future__ import annotations

import numpy as np
import torch
from helpers.range_data import PROJECTION, make_sequence

from diffslam.experiments.dslr.navigation import navigation_points
from diffslam.experiments.range_images.config import CropParams, PreprocessParams
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, real_returns, to_polar

CROP = CropParams(row_start=0, row_stop=8, column_step=1)
PRE = PreprocessParams(min_planar_radius_m=1.0)


def holed_scans() -> tuple[np.ndarray, np.ndarray]:
    """Two frames of the test street with holes (no return) and a short return (0.4 m planar) punched in, and
    the (2, h, w) bool pixels that keep a real return."""
    scans = make_sequence("a", 2).static[..., :4].copy()
    holes = np.zeros(scans.shape[:3], dtype=bool)
    holes[:, 2, 5:12] = holes[:, 6, 40:44] = True
    scans[holes] = 0.0
    scans[0, 4, 20, :3] = [0.4, 0.0, -0.2]  # a return from inside the vehicle, nearer than the planar minimum
    real = (np.abs(scans[..., :3]).sum(-1) > 0) & ~holes
    real[0, 4, 20] = False
    return scans, real


def test_real_returns_mark_exactly_the_pixels_of_the_scan_itself():
    scans, real = holed_scans()
    assert np.array_equal(real_returns(scans, CROP, PRE), real)


def test_no_hole_filled_pixel_becomes_a_navigation_point():
    scans, real = holed_scans()
    scale = planar_maximum(scans, PRE)
    polar = torch.from_numpy(to_polar(scans, CROP, PRE, scale))
    layout = RangeLayout.from_sensor(PROJECTION, CROP, scale)
    assert (polar[:, 0][torch.from_numpy(~real)] > 0).any()  # the fill put copies into the holes...
    points = navigation_points(polar, torch.from_numpy(real_returns(scans, CROP, PRE)), layout)
    has_point = np.abs(points).sum(-1) > 0
    assert np.array_equal(has_point, real)  # ...and none of them reaches the cloud
    kept = points[has_point]
    source = scans[..., :3][real].astype(np.float64)
    assert np.abs(np.linalg.norm(kept, axis=1) - np.linalg.norm(source, axis=1)).max() < 1e-3


def test_a_translation_adds_the_pixels_its_mask_rewrote_and_drops_those_it_emptied():
    scans, real = holed_scans()
    scale = planar_maximum(scans, PRE)
    polar = torch.from_numpy(to_polar(scans, CROP, PRE, scale))
    layout = RangeLayout.from_sensor(PROJECTION, CROP, scale)
    rewritten = torch.zeros(real.shape, dtype=torch.bool)
    rewritten[:, 2, 5:8] = True  # the translator inpainted part of a hole
    out = polar.clone()
    out[1, :, 3, 30] = 0.0  # and emptied a pixel that held a return
    returns = torch.from_numpy(real) | rewritten
    has_point = np.abs(navigation_points(out, returns, layout)).sum(-1) > 0
    expected = real | rewritten.numpy()
    expected[1, 3, 30] = False
    assert np.array_equal(has_point, expected)
