"""The simulator: deterministic, paired static/dynamic scans, returns on the true surfaces, terrain-following
poses, elevation grids that agree with the ground returns, actors that occlude the static scene."""

import numpy as np
import pytest

from diffslam.config.data import DataParams, SensorParams
from diffslam.data.frame import DYNAMIC, GROUND, STATIC, UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.data.sim.ground import Ground
from diffslam.data.sim.raycast import cast_terrain
from diffslam.data.sim.road import Road
from diffslam.data.sim.roadside import Roadside
from diffslam.data.sim.terrain import Terrain
from diffslam.data.sim.world import build_world, simulate_sequence

SENSOR = SensorParams(beams=32, width=128, max_range=50.0)


@pytest.fixture(scope="module")
def seq():
    return simulate_sequence(DataParams(), SENSOR, 4, np.random.default_rng(7))


def test_shapes_and_label_values(seq):
    assert seq.dynamic.shape == seq.static.shape == (4, 32, 128, 5)
    assert seq.labels.shape == (4, 32, 128) and seq.labels.dtype == np.int8
    assert seq.poses.shape == (4, 4, 4) and seq.elevation.shape == (4, 100, 100)
    assert set(np.unique(seq.labels)) <= {UNLABELLED, GROUND, STATIC, DYNAMIC}
    valid = seq.dynamic[..., 3] > 0
    np.testing.assert_array_equal(seq.labels == UNLABELLED, ~valid)
    # xyz is range along the pixel's ray
    np.testing.assert_allclose(np.linalg.norm(seq.dynamic[..., :3], axis=-1), seq.dynamic[..., 3], atol=1e-4)
    assert seq.dynamic[..., 3].max() <= SENSOR.max_range
    assert 0 <= seq.dynamic[..., 4].min() and seq.dynamic[..., 4].max() <= 1


def test_deterministic_for_a_seed(seq):
    again = simulate_sequence(DataParams(), SENSOR, 4, np.random.default_rng(7))
    np.testing.assert_array_equal(seq.dynamic, again.dynamic)
    np.testing.assert_array_equal(seq.labels, again.labels)
    other = simulate_sequence(DataParams(), SENSOR, 4, np.random.default_rng(8))
    assert not np.array_equal(seq.poses, other.poses)


def test_actors_only_occlude(seq):
    """Where the dynamic scan sees an actor, the static scan sees something farther or nothing; elsewhere the
    two differ by the independent noise and dropout only."""
    dyn_hit = seq.labels == DYNAMIC
    assert dyn_hit.any()
    sta, dyn = seq.static[..., 3], seq.dynamic[..., 3]
    both = dyn_hit & (sta > 0)
    assert np.all(sta[both] > dyn[both] - 0.2)
    same = (~dyn_hit) & (sta > 0) & (dyn > 0)
    assert np.median(np.abs(sta[same] - dyn[same])) < 4 * SENSOR.range_noise_std


def test_poses_are_rigid_and_follow_the_drive(seq):
    rot = seq.poses[:, :3, :3]
    np.testing.assert_allclose(rot @ rot.transpose(0, 2, 1), np.broadcast_to(np.eye(3), rot.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-9)
    step = np.linalg.norm(np.diff(seq.poses[:, :3, 3], axis=0), axis=1)
    lo, hi = DataParams().ego.speed_range
    assert np.all(step > 0.9 * lo / 10) and np.all(step < 1.1 * hi / 10)


def test_ground_returns_match_the_elevation_grid(seq):
    """Ground returns (sensor frame) lie at the grid's terrain height of their cell, up to noise and the
    height change within one 1 m cell."""
    grid = GridSpec()
    img, lab, elev = seq.dynamic[0], seq.labels[0], seq.elevation[0]
    pts = img[lab == GROUND][:, :3]
    ix, iy, inside = grid.cell_index(pts)
    err = pts[inside, 2] - elev[ix[inside], iy[inside]]
    assert np.median(np.abs(err)) < 0.1
    assert np.percentile(np.abs(err), 95) < 0.3
    # the sensor rides its mounting height above the ground under it
    assert abs(elev[50, 50] + SENSOR.height) < 0.3


def test_terrain_ray_hits_lie_on_the_surface():
    """Also across curbs, ditches and banks: the marching bound holds for the whole ground field."""
    rng = np.random.default_rng(0)
    data = DataParams()
    terrain = Terrain.random(data.terrain, rng)
    road = Road.random(-100, 100, data.ego, rng)
    roadside = Roadside.random(road, data.scene, data.roadside, rng)
    field = Ground.build(terrain, road, 4.0, 60.0, roadside=roadside).field
    origin = np.array([0.0, 0.0, field.height(0.0, 0.0) + 1.7])
    el = np.deg2rad(rng.uniform(-25, 2, 2000))
    az = rng.uniform(-np.pi, np.pi, 2000)
    dirs = np.stack((np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)), axis=1)
    t, cos = cast_terrain(origin, dirs, field, np.full(2000, 80.0))
    hit = np.isfinite(t)
    assert hit.mean() > 0.8
    p = origin + t[hit, None] * dirs[hit]
    assert np.abs(p[:, 2] - field.height(p[:, 0], p[:, 1])).max() < 0.02
    # nothing on the way: the ray stays above the terrain before its hit
    for f in (0.3, 0.6, 0.9):
        q = origin + f * t[hit, None] * dirs[hit]
        assert np.all(q[:, 2] - field.height(q[:, 0], q[:, 1]) > -0.02)
    assert np.all((cos[hit] > 0) & (cos[hit] <= 1))


def test_terrain_respects_the_slope_bound():
    params = DataParams().terrain
    terrain = Terrain.random(params, np.random.default_rng(1))
    x, y = np.meshgrid(np.linspace(-300, 300, 400), np.linspace(-300, 300, 400))
    gx, gy = terrain.gradient(x, y)
    assert np.hypot(gx, gy).max() <= terrain.max_slope + 1e-9
    h = terrain.height(x, y)
    assert h.max() - h.min() > 2.0  # metres of relief over the area


def test_the_ego_lane_is_clear_of_static_objects():
    """No building, wall or parked car stands where the ego vehicle drives (within 1 m of its footprint)."""
    world = build_world(DataParams(), SensorParams(), 300, np.random.default_rng(3))
    boxes = world.static[0]
    c, s = np.cos(boxes.yaw), np.sin(boxes.yaw)
    rel = world.poses[:, None, :2, 3] - boxes.centre[None, :, :2]
    u, v = c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]
    assert not ((np.abs(u) < boxes.half[:, 0] + 1) & (np.abs(v) < boxes.half[:, 1] + 1)).any()
    heading = np.unwrap(np.arctan2(world.poses[:, 1, 0], world.poses[:, 0, 0]))
    assert np.degrees(np.abs(np.diff(heading)).sum()) > 15  # a drive of this length turns
