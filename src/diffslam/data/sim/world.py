"""One synthetic sequence: a world (terrain, road, static scene, actors) and the ego drive through it.

`simulate_sequence` is deterministic for a given numpy Generator: the world is drawn first, then each sweep
draws its own noise in order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from diffslam.config.data import DataParams, SensorParams
from diffslam.data.grid import GridSpec
from diffslam.data.sim.actors import Actors, ego_lateral
from diffslam.data.sim.ground import Ground
from diffslam.data.sim.lidar import Lidar
from diffslam.data.sim.road import Road
from diffslam.data.sim.roadside import Roadside
from diffslam.data.sim.scene import OpenStretches, static_scene
from diffslam.data.sim.terrain import HeightField, Terrain
from diffslam.data.sim.trajectory import arc_lengths, curve_limited_arc, speed_profile, vehicle_poses


@dataclass
class SimulatedSequence:
    """Arrays of one simulated sequence (see `diffslam.data.benchmark.Sequence` for shapes and units)."""

    dynamic: np.ndarray
    static: np.ndarray
    labels: np.ndarray
    poses: np.ndarray
    elevation: np.ndarray
    rel_speed: np.ndarray


def elevation_grid(terrain: HeightField, pose: np.ndarray, grid: GridSpec, iterations: int = 4) -> np.ndarray:
    """(nx, ny) float32: the height z, in the sensor frame, at which each cell centre's vertical line (in the
    sensor frame) meets the terrain. Solved by fixed-point iteration (the sensor is tilted by only a few degrees)."""
    xc, yc = grid.centres()
    x, y = np.meshgrid(xc, yc, indexing="ij")
    z = np.full_like(x, -pose[2, 3] + terrain.height(pose[0, 3], pose[1, 3]))
    rot, origin = pose[:3, :3], pose[:3, 3]
    for _ in range(iterations):
        world = np.stack((x, y, z), -1) @ rot.T + origin
        z = z - (world[..., 2] - terrain.height(world[..., 0], world[..., 1])) / rot[2, 2]
    return z.astype(np.float32)


@dataclass(frozen=True)
class World:
    """Everything one sequence's sweeps are cast against, and the ego drive: `arc` (T,) metres driven along the
    road, `speed` (T,) m/s along it and `poses` (T, 4, 4) sensor-to-world at each sweep."""

    road: Road
    ground: Ground
    static: list
    actors: Actors
    arc: np.ndarray
    speed: np.ndarray
    poses: np.ndarray


def build_world(data: DataParams, sensor: SensorParams, frames: int, rng: np.random.Generator) -> World:
    """Draw a world around a drive of `frames` sweeps (at `data.ego.rate_hz`); the road reaches
    `sensor.max_range` + 40 m beyond both ends of the drive at the profile's speeds (the drive, slowed for
    bends, ends before that), the sampled ground `sensor.max_range` + 10 m beyond the drive."""
    speeds = speed_profile(frames, data.ego, rng)
    arc = arc_lengths(speeds, data.ego.rate_hz)
    margin = sensor.max_range + 40.0
    road = Road.random(-margin, arc[-1] + margin, data.ego, rng, drive_m=float(arc[-1]))
    arc = curve_limited_arc(road, speeds, data.ego)
    terrain = Terrain.random(data.terrain, rng)
    roadside = Roadside.random(road, data.scene, data.roadside, rng)
    # the ground is sampled where the sensor can see it: within its range (and a car length) of the drive
    drive_xy, _ = road.pose2d(arc)
    ground = Ground.build(terrain, road, data.scene.road_half_width, sensor.max_range + 10.0, roadside=roadside,
                          around=drive_xy)
    open_road = OpenStretches.random(road, data.scene.open_stretch_share, rng)
    static = static_scene(road, ground.field, data.scene, open_road, rng)
    actors = Actors.random(road, ground.field, data.scene, frames / data.ego.rate_hz, open_road, rng)
    poses = vehicle_poses(road, ground.field, arc, ego_lateral(data.scene), sensor.height)
    speed = np.gradient(arc) * data.ego.rate_hz if len(arc) > 1 else np.zeros(len(arc))
    return World(road, ground, static, actors, arc, speed, poses)


def simulate_sequence(data: DataParams, sensor: SensorParams, frames: int, rng: np.random.Generator,
                      desc: str = "", sweeps: int | None = None) -> SimulatedSequence:
    """Draw a world (`build_world`) for a drive of `frames` sweeps of `sensor` and cast them.

    `sweeps` < `frames` casts only the first ones: the same world and the same first sweeps as the whole
    sequence (each sweep draws its noise after the previous one), for benchmarks on part of a long run."""
    world = build_world(data, sensor, frames, rng)
    n = frames if sweeps is None else min(sweeps, frames)
    lidar = Lidar(sensor)
    grid = GridSpec(**data.grid.model_dump())
    h, w = lidar.shape
    out = SimulatedSequence(np.empty((n, h, w, 5), np.float32), np.empty((n, h, w, 5), np.float32),
                            np.empty((n, h, w), np.int8), world.poses[:n],
                            np.empty((n, *grid.shape), np.float32), np.empty((n, h, w), np.float16))
    for i in tqdm(range(n), desc=desc or "simulate", unit="sweep", leave=False):
        time_s = i / data.ego.rate_hz
        actors, speeds = world.actors.at(time_s, world.arc[i], world.speed[i])
        out.dynamic[i], out.static[i], out.labels[i], out.rel_speed[i] = lidar.sweep(
            world.poses[i], world.ground, world.static, actors, rng, speeds)
        out.elevation[i] = elevation_grid(world.ground.field, world.poses[i], grid)
    return out
