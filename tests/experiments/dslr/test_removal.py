"""The dynamic-removal references: the visibility check flags what a neighbouring frame sees through and keeps
what moves with the sensor; DUFOMap runs on organised scans; a sequence KISS-ICP cannot track fails with its
reason, never with silent labels."""

import numpy as np
import pytest
import torch

from diffslam.data.projection import SphericalProjection
from diffslam.experiments.dslr.config import NavigationParams, RemovalParams
from diffslam.experiments.dslr.removal import RemovalFailed, dufomap_dynamic, remove_dynamic, visibility_dynamic

PROJECTION = SphericalProjection.uniform(8, 5.0, -5.0, 64)
DIRS = PROJECTION.ray_directions(torch.zeros((), dtype=torch.float64)).numpy()


def _scans(object_in: tuple[int, ...], co_moving: bool = False):
    """(points (T, 8, 64, 3), valid, poses, object mask (T, 8, 64)): a sensor moving 0.5 m a frame along x towards
    a wall at x = 20; in the frames `object_in` an object stands at x = 8, or (`co_moving`) a 10 m truck drives
    beside the sensor at its speed, its side 3 m to the right."""
    frames = 4
    poses = np.tile(np.eye(4), (frames, 1, 1))
    poses[:, 0, 3] = 0.5 * np.arange(frames)
    points, valid, masks = [], [], []
    dx, dy = DIRS[..., 0], DIRS[..., 1]
    for t in range(frames):
        px = poses[t, 0, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            wall = np.where(dx > 0.2, (20.0 - px) / dx, np.inf)
            if co_moving:  # the sensor frame: the truck's side y = -3, x in [-5, 5], z in [-1.5, 1.5]
                near = np.where(dy < -0.1, -3.0 / dy, np.inf)
                hit = near[..., None] * DIRS
                on_object = np.isfinite(near) & (np.abs(hit[..., 0]) < 5.0) & (np.abs(hit[..., 2]) < 1.5)
            else:
                near = (8.0 - px) / dx
                hit = near[..., None] * DIRS
                on_object = (dx > 0.2) & (np.abs(hit[..., 1]) < 1.5) & (np.abs(hit[..., 2]) < 1.0)
        on_object &= t in object_in
        rng = np.where(on_object, near, wall)
        ok = np.isfinite(rng) & (rng < 60)
        points.append(np.where(ok[..., None], rng[..., None] * DIRS, 0.0))
        valid.append(ok)
        masks.append(on_object)
    return np.stack(points), np.stack(valid), poses, np.stack(masks)


def test_visibility_flags_what_a_neighbour_sees_through():
    points, valid, poses, obj = _scans(object_in=(0,))
    dynamic = visibility_dynamic(points, valid, poses, PROJECTION, RemovalParams())
    assert obj[0].sum() > 10
    assert dynamic[0][obj[0]].mean() > 0.9  # the object of frame 0: later frames see the wall behind it
    # the wall is seldom flagged: only where the neighbour's pixel grid samples a grazing wall at another range
    assert dynamic[valid & ~obj].mean() < 0.05


def test_visibility_keeps_most_of_an_object_that_moves_with_the_sensor():
    points, valid, poses, obj = _scans(object_in=(0, 1, 2, 3), co_moving=True)
    dynamic = visibility_dynamic(points, valid, poses, PROJECTION, RemovalParams())
    # its side is never seen through; only the strip its rear end uncovers between frames is
    assert obj.sum() > 40 and dynamic[obj].mean() < 0.3


def test_dufomap_labels_every_return():
    points, valid, poses, obj = _scans(object_in=(0,))
    dynamic = dufomap_dynamic(points, valid, poses, RemovalParams())
    assert dynamic.shape == valid.shape and dynamic.dtype == bool
    assert not dynamic[~valid].any()


def test_no_poses_is_a_failure_with_its_reason():
    points, valid, _, _ = _scans(object_in=())
    empty = np.zeros_like(valid)
    with pytest.raises(RemovalFailed, match="no poses"):
        remove_dynamic("dufomap", points, empty, PROJECTION, NavigationParams(), RemovalParams())
    bad = np.full((4, 4, 4), np.nan)
    with pytest.raises(RemovalFailed, match="non-finite"):
        remove_dynamic("visibility", points, valid, PROJECTION, NavigationParams(), RemovalParams(), poses=bad)
