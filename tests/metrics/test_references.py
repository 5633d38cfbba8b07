"""The reference predictors of every table (diffslam.metrics.references)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from helpers.range_data import PROJECTION, make_sequence

from diffslam.data.frame import GROUND, STATIC
from diffslam.data.grid import GridSpec
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.range_images.config import CropParams, PreprocessParams
from diffslam.experiments.range_images.losses import chamfer_per_scan
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, to_polar
from diffslam.metrics.ground import frame_scores
from diffslam.metrics.references import (
    constant_elevation,
    copy_input,
    mean_scan,
    pool_code,
    pooled_code,
    pooled_shape,
    ransac_plane,
)

CROP = CropParams(row_start=0, row_stop=8, column_step=2)
PRE = PreprocessParams(min_planar_radius_m=1.0)
GRID = GridSpec(-10.0, 10.0, -10.0, 10.0, 1.0)


def _polar(frames: int = 3):
    seq = make_sequence("a", frames)
    scale = planar_maximum(seq.static, PRE)
    layout = RangeLayout.from_sensor(PROJECTION, CROP, scale)
    static = torch.from_numpy(to_polar(seq.static, CROP, PRE, scale))
    dynamic = torch.from_numpy(to_polar(seq.dynamic, CROP, PRE, scale))
    return static, dynamic, layout


def test_copy_input_of_a_static_scan_has_chamfer_zero_and_of_a_dynamic_one_not():
    static, dynamic, layout = _polar()
    assert np.allclose(chamfer_per_scan(copy_input(static), static, layout), 0)
    assert (chamfer_per_scan(copy_input(dynamic), static, layout) > 0).all()
    out = copy_input(static)
    out += 1
    assert not torch.equal(out, static)


def test_mean_scan_is_the_frame_mean_for_every_frame():
    static, _, layout = _polar(4)
    ref = mean_scan(static, 5)
    assert ref.shape == (5, *static.shape[1:])
    assert torch.allclose(ref[3], static.mean(0))
    assert np.allclose(chamfer_per_scan(mean_scan(static[:1], 1), static[:1], layout), 0)
    with pytest.raises(DataError):
        mean_scan(static[:0], 1)


@pytest.mark.parametrize(("h", "w", "latent"), [(40, 256, 128), (16, 512, 128), (8, 32, 8), (40, 128, 160)])
def test_pooled_code_keeps_the_latents_number_of_values(h, w, latent):
    images = torch.rand(2, 2, h, w)
    code = pool_code(images, latent)
    assert code[0].numel() == latent
    assert pooled_code(images, latent).shape == images.shape


def test_pooled_shape_prefers_square_cells_and_rejects_impossible_codes():
    assert pooled_shape(40, 256, 2, 128) == (4, 16)  # 10 x 16 pixel cells, not 20 x 8 or 5 x 32
    with pytest.raises(ParamsError):
        pooled_shape(40, 256, 2, 127)
    with pytest.raises(ParamsError):
        pooled_shape(2, 2, 2, 64)


def test_pooled_code_is_exact_on_constant_images_and_loses_detail_otherwise():
    flat = torch.full((1, 2, 8, 32), 0.3)
    assert torch.allclose(pooled_code(flat, 8), flat)
    static, _, layout = _polar()
    coarse, fine = pooled_code(static, 8), pooled_code(static, 128)
    assert (chamfer_per_scan(coarse, static, layout) > chamfer_per_scan(fine, static, layout)).all()


def test_constant_elevation_is_the_mean_of_known_training_cells():
    train = np.array([[[-1.0, np.nan], [-2.0, -3.0]], [[np.nan, np.nan], [-2.0, np.nan]]])
    ref = constant_elevation(train, (3, 4))
    assert ref.shape == (3, 4) and np.allclose(ref, -2.0)
    with pytest.raises(DataError):
        constant_elevation(np.full((1, 2, 2), np.nan), (2, 2))


def _planar_scene(rng, a=0.03, b=-0.02, c0=-1.73, walls=True):
    """Ground points on z = a x + b y + c0 (x < 5.5 m) and (optionally) a vertical wall at x = 6 m holding
    more points than the ground, so that RANSAC's first plane is the wall."""
    xy = np.column_stack((rng.uniform(-9.5, 5.5, 3000), rng.uniform(-9.5, 9.5, 3000)))
    ground = np.column_stack((xy, a * xy[:, 0] + b * xy[:, 1] + c0))
    parts, labels = [ground], [np.full(len(ground), GROUND, np.int8)]
    if walls:
        wy = rng.uniform(-9.5, 9.5, size=4000)
        wz = rng.uniform(c0 + 1.0, 4.0, size=4000)
        parts.append(np.column_stack((np.full(4000, 6.0), wy, wz)))
        labels.append(np.full(4000, STATIC, np.int8))
    return np.concatenate(parts), np.concatenate(labels)


def test_ransac_plane_of_a_planar_scene_is_exact_and_skips_walls():
    rng = np.random.default_rng(0)
    a, b, c0 = 0.03, -0.02, -1.73
    points, labels = _planar_scene(rng, a, b, c0)
    elevation, ground = ransac_plane(points, GRID, distance_threshold=0.05)
    xc, yc = GRID.centres()
    assert np.allclose(elevation, a * xc[:, None] + b * yc[None, :] + c0, atol=1e-4)
    assert np.array_equal(ground, labels == GROUND)
    scores = frame_scores(points, labels, elevation, elevation, GRID)
    assert scores.iou == 1.0 and scores.mse == 0.0
    again, _ = ransac_plane(points, GRID, distance_threshold=0.05)
    assert np.array_equal(again, elevation)


@pytest.mark.parametrize("scene", [2, 3])
def test_ransac_plane_is_repeatable_on_a_bumpy_ground(scene):
    """Rolling terrain has many near-best planes: with Open3D's threads sharing the seeded sampler, 20 calls
    gave two different planes on each of these scenes (2 threads); on one thread they give one. Open3D's own
    thread limit is left as it was."""
    import open3d as o3d

    rng = np.random.default_rng(scene)
    xy = rng.uniform(-9.5, 9.5, size=(6000, 2))
    z = -1.73 + 0.2 * np.sin(xy[:, 0] / 2) + 0.15 * np.cos(xy[:, 1] / 3) + rng.normal(0, 0.05, 6000)
    points = np.column_stack((xy, z))
    threads = o3d.utility.get_max_threads()
    planes = {ransac_plane(points, GRID)[0].tobytes() for _ in range(20)}
    assert len(planes) == 1
    assert o3d.utility.get_max_threads() == threads


def test_ransac_plane_ignores_missing_returns_and_fails_without_a_ground():
    rng = np.random.default_rng(1)
    points, _ = _planar_scene(rng, walls=False)
    padded = np.concatenate((points, np.zeros((500, 3))))
    elevation, ground = ransac_plane(padded, GRID, distance_threshold=0.05)
    assert not ground[-500:].any() and np.allclose(elevation.mean(), -1.73, atol=1e-3)
    wall = np.column_stack((np.full(500, 3.0), rng.uniform(-5, 5, (500, 2))))
    with pytest.raises(DataError):
        ransac_plane(wall, GRID, attempts=1)
