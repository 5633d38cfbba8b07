"""The traffic that fools scan matching: vehicles driving with the ego (their relative speed), trucks, parked
cars labelled dynamic and absent from the static scans, open stretches without buildings, and the per-pixel
relative speed the benchmark stores."""

import numpy as np
import pytest

from diffslam.config.data import DataParams, SceneParams, SensorParams
from diffslam.data.frame import DYNAMIC
from diffslam.data.sim.actors import CAR, PEDESTRIAN, TRUCK, ego_lateral, lane_width
from diffslam.data.sim.scene import OpenStretches, static_scene
from diffslam.data.sim.world import build_world, simulate_sequence
from diffslam.data.stats import CO_MOVING_MPS, input_pixel_figures
from diffslam.experiments.range_images.config import CropParams

SENSOR = SensorParams(beams=32, width=256, max_range=60.0)


@pytest.fixture(scope="module")
def world():
    return build_world(DataParams(), SENSOR, 60, np.random.default_rng(3))


def test_platoon_moves_with_the_ego(world):
    actors, p = world.actors, DataParams().scene
    platoon = actors.follows_ego & np.isclose(actors.lateral, ego_lateral(p) - lane_width(p))
    assert platoon.sum() == p.platoon_vehicles
    for t in range(0, 60, 7):
        rel = actors.relative_speed(t / 10, world.arc[t], world.speed[t])
        assert (rel[platoon] < CO_MOVING_MPS).all()
        gaps = np.abs(actors.arc(t / 10, world.arc[t])[platoon] - world.arc[t])
        assert gaps.min() <= 15.0 + 1.0  # the nearest of the platoon stays within reach of the ego
        oncoming = ~actors.follows_ego & (actors.speed < 0)
        assert (rel[oncoming] > world.speed[t]).all()  # oncoming traffic closes at more than the ego's speed


def test_vehicles_in_the_same_lane_never_overlap(world):
    actors = world.actors
    for lateral in np.unique(actors.lateral[actors.follows_ego]):
        same = actors.follows_ego & (actors.lateral == lateral)
        for t in range(0, 60, 5):
            s = actors.arc(t / 10, world.arc[t])[same]
            half = actors.length[same] / 2
            order = np.argsort(s)
            assert (np.diff(s[order]) > (half[order][1:] + half[order][:-1])).all()
        ego_clear = np.abs(actors.arc(0.0, world.arc[0])[same] - world.arc[0])
        if np.isclose(lateral, ego_lateral(DataParams().scene)):
            assert (ego_clear > 2.2 + actors.length[same] / 2).all()


def test_trucks_are_large_and_parked_cars_are_dynamic_and_still(world):
    actors = world.actors
    assert (actors.kind == TRUCK).any() and (actors.length[actors.kind == TRUCK] >= 7.0).all()
    assert (actors.height[actors.kind == TRUCK] >= 3.0).all()
    parked = (actors.kind == CAR) & ~actors.follows_ego & (actors.speed == 0)
    assert parked.any()
    rel = actors.relative_speed(1.0, world.arc[10], world.speed[10])
    np.testing.assert_allclose(rel[parked], world.speed[10], rtol=0.05)  # stopped: it closes at the ego's speed
    groups, speeds = actors.at(1.0, world.arc[10], world.speed[10])
    assert (groups[0].label == DYNAMIC).all() and len(speeds[0]) == len(groups[0].label)
    assert len(speeds[1]) == len(groups[1].label) <= (actors.kind == PEDESTRIAN).sum()


def test_parked_cars_leave_the_static_scene_when_dynamic():
    scene = SceneParams(open_stretch_share=0.0)
    data = DataParams(scene=scene)
    world_dyn = build_world(data, SENSOR, 10, np.random.default_rng(5))
    road, ground = world_dyn.road, world_dyn.ground.field
    none = OpenStretches(np.zeros(0), np.zeros(0))
    static_boxes = static_scene(road, ground, scene, none, np.random.default_rng(1))[0]
    with_parked = static_scene(road, ground, scene.model_copy(update={"parked_cars_dynamic": False}), none,
                               np.random.default_rng(1))[0]
    assert len(with_parked.label) > len(static_boxes.label)  # the cars are in the static scene only when static


def test_open_stretches_hold_no_buildings(world):
    rng = np.random.default_rng(0)
    road = world.road
    stretches = OpenStretches.random(road, 0.5, rng)
    s = np.linspace(road.s0, road.s_max, 20001)
    share = stretches.contains(s).mean()
    assert 0.25 < share < 0.75
    scene = SceneParams(buildings_per_100m=30.0, building_gap_prob=0.0)
    boxes = static_scene(road, world.ground.field, scene, stretches, rng)[0]
    tall = boxes.half[:, 2] > 2.5  # buildings, not walls or parked cars
    assert tall.any()
    # every building's arc length (its nearest centreline sample) lies off the open stretches, give or take
    # the building's own half length
    step = (road.s_max - road.s0) / (len(road.heading) - 1)
    nearest = road.s0 + road.nearest_sample(boxes.centre[tall, :2]) * step
    inside = stretches.contains(nearest) & stretches.contains(nearest - 8.0) & stretches.contains(nearest + 8.0)
    assert not inside.any()


def test_the_benchmark_stores_each_dynamic_pixel_speed():
    seq = simulate_sequence(DataParams(), SENSOR, 12, np.random.default_rng(11))
    dynamic = seq.labels == DYNAMIC
    assert dynamic.any()
    assert np.isfinite(seq.rel_speed[dynamic]).all() and np.isnan(seq.rel_speed[~dynamic]).all()
    figures = input_pixel_figures(seq.labels, seq.rel_speed, CropParams(row_start=0, row_stop=32, column_step=2))
    assert 0 < figures["dynamic_pixel_share"] < 1
    assert figures["co_moving_share"] > 0  # the platoon and the queue move with the ego


def test_input_pixel_figures_count_the_crop_only():
    labels = np.zeros((3, 4, 8), np.int8)
    labels[:, 0] = DYNAMIC  # the top row, cropped away
    labels[0, 2, :4] = DYNAMIC
    speed = np.full(labels.shape, np.nan, np.float32)
    speed[labels == DYNAMIC] = 5.0
    speed[0, 2, :2] = 0.5
    figures = input_pixel_figures(labels, speed, CropParams(row_start=1, row_stop=4, column_step=1))
    assert figures["dynamic_pixel_share"] == 0.0  # median over frames: two of three frames have none
    assert figures["co_moving_share"] == pytest.approx(0.5)
    assert np.isnan(input_pixel_figures(labels, None, CropParams(row_start=0, row_stop=4, column_step=1))[
        "co_moving_share"])


def test_a_set_can_change_the_scene_of_its_worlds():
    from diffslam.errors import ParamsError

    data = DataParams.model_validate({"ard16": {"scene": {"lanes_per_side": 3, "ego_lane": 1,
                                                          "road_half_width": 10.5}}})
    scene = data.scene_of("ard16")
    assert scene.lanes_per_side == 3 and ego_lateral(scene) == pytest.approx(-5.25)
    assert data.scene_of("carla64") == data.scene  # the others keep data.scene
    assert scene.truck_share == data.scene.truck_share
    with pytest.raises((ValueError, ParamsError), match="ard16.scene: unknown key"):
        DataParams.model_validate({"ard16": {"scene": {"lane_count": 3}}})
    with pytest.raises((ValueError, ParamsError), match="truck_share"):
        DataParams.model_validate({"ard16": {"scene": {"truck_share": 2.0}}})


def test_a_middle_lane_has_platoons_on_both_sides():
    scene = SceneParams(lanes_per_side=3, ego_lane=1, road_half_width=10.5, platoon_vehicles=2)
    world = build_world(DataParams(scene=scene), SENSOR, 20, np.random.default_rng(2))
    actors = world.actors
    beside = actors.follows_ego & ~np.isclose(actors.lateral, ego_lateral(scene))
    assert sorted(set(np.round(actors.lateral[beside], 2))) == [-8.75, -1.75]
    assert beside.sum() == 4
