"""Range image <-> points: torch round trips, differentiability, and agreement of the numpy organiser."""

import numpy as np
import torch

from diffslam.data.organise import to_range_image
from diffslam.data.projection import SphericalProjection, polar_to_xyz, xyz_to_polar

PROJ = SphericalProjection.uniform(16, 2.0, -24.8, 64)


def test_unproject_then_project_returns_the_pixels():
    ranges = torch.rand(16, 64, dtype=torch.float64) * 50 + 1
    row, col, rng = PROJ.project(PROJ.unproject(ranges))
    rows, cols = torch.meshgrid(torch.arange(16), torch.arange(64), indexing="ij")
    assert torch.equal(row, rows) and torch.equal(col, cols)
    torch.testing.assert_close(rng, ranges)


def test_polar_round_trip_and_gradients():
    ranges = (torch.rand(2, 16, 64, dtype=torch.float64) * 30 + 2).requires_grad_()
    xyz = PROJ.unproject(ranges)
    polar = xyz_to_polar(xyz)
    assert polar.shape == (2, 2, 16, 64)
    back = polar_to_xyz(polar, PROJ.azimuths(ranges))
    torch.testing.assert_close(back, xyz)
    back.sum().backward()
    assert torch.isfinite(ranges.grad).all() and ranges.grad.abs().sum() > 0


def test_numpy_organiser_matches_the_torch_projection():
    rng = np.random.default_rng(0)
    ranges = rng.uniform(2, 40, (16, 64))
    xyz = PROJ.unproject(torch.from_numpy(ranges)).numpy()
    points = np.concatenate((xyz.reshape(-1, 3), rng.uniform(0, 1, (16 * 64, 1))), axis=1).astype(np.float32)
    labels = rng.integers(0, 3, len(points)).astype(np.int8)
    image, label_image = to_range_image(points[::-1], PROJ, labels[::-1])
    np.testing.assert_allclose(image[..., 3], ranges, rtol=1e-5)
    np.testing.assert_array_equal(label_image.ravel(), labels)
    np.testing.assert_allclose(image[..., :3].reshape(-1, 3), points[:, :3])


def test_organiser_keeps_the_nearest_point_per_pixel():
    direction = PROJ.unproject(torch.ones(16, 64, dtype=torch.float64))[3, 10].numpy()
    pts = np.array([[*(direction * 20), 0.1], [*(direction * 5), 0.9], [0, 0, 50, 0.5]], np.float32)
    image, _ = to_range_image(pts, PROJ)
    assert np.isclose(image[3, 10, 3], 5, atol=1e-4) and np.isclose(image[3, 10, 4], 0.9)
    assert (image[..., 3] > 0).sum() == 1  # the point straight up is outside the beams
