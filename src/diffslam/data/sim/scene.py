"""The static scene along the road: buildings or walls, poles, trees and parked cars on both sides.

Objects stand on the ground field (terrain plus the road's cross-section): poles, trees and pedestrians on the
raised sidewalk, parked cars in the parking strip, buildings on their lowest ground behind the sidewalk.

Cross-section of the road (lateral offsets from the centreline, metres, mirrored on the left): driving lanes
in [0, w] (w = road_half_width), a parking strip [w, w + 2], a sidewalk [w + 2, w + 2 + sidewalk], then
buildings set back 0.5-4 m further. Objects are spaced along the road at the densities of `SceneParams`.
"""

from __future__ import annotations

import numpy as np

from diffslam.config.data import SceneParams
from diffslam.data.sim import shapes
from diffslam.data.sim.primitives import Boxes, Cylinders, Ellipsoids, concat
from diffslam.data.sim.road import Road
from diffslam.data.sim.terrain import Terrain

PARKING_M = 2.0
"""Width of the parking strip beside the lanes."""


def _slots(road: Road, per_100m: float, rng: np.random.Generator) -> np.ndarray:
    """Arc lengths of objects placed about every 100 / per_100m metres with jitter."""
    if per_100m <= 0:
        return np.zeros(0)
    spacing = 100.0 / per_100m
    s = np.arange(road.s0 + rng.uniform(0, spacing), road.s_max, spacing)
    return s + rng.uniform(-0.3, 0.3, len(s)) * spacing


def _place(road: Road, terrain: Terrain, s: np.ndarray, lateral: np.ndarray):
    xy, heading = road.pose2d(s, lateral)
    return xy, heading, terrain.height(xy[:, 0], xy[:, 1])


def _footprint_low(terrain: Terrain, xy: np.ndarray, heading: np.ndarray, size: np.ndarray,
                   ground: np.ndarray) -> np.ndarray:
    """(N,) the lowest terrain height under the corners and centre of boxes of `size` (N, >=2) at `xy`: a
    building on a bank or beside a ditch stands on its lowest ground, leaving no gap under a wall."""
    c, s = np.cos(heading), np.sin(heading)
    low = ground
    for sx, sy in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
        u, v = sx * size[:, 0] / 2, sy * size[:, 1] / 2
        corner = xy + np.stack((c * u - s * v, s * u + c * v), axis=1)
        low = np.minimum(low, terrain.height(corner[:, 0], corner[:, 1]))
    return low


def _off_road(road: Road, xy: np.ndarray, clearance: float) -> np.ndarray:
    """Mask of positions at least `clearance` metres from the centreline (a turn elsewhere can bring the road
    back near an object)."""
    return road.distance_to(xy) >= clearance


def static_scene(road: Road, terrain: Terrain, p: SceneParams, rng: np.random.Generator) -> list:
    """[Boxes, Cylinders, Ellipsoids] of the whole static scene along `road`."""
    w, walk = p.road_half_width, p.sidewalk_width
    boxes: list[Boxes] = []
    cylinders: list[Cylinders] = []
    crowns: list[Ellipsoids] = []
    for side in (-1.0, 1.0):
        # buildings (or, in a gap, sometimes a wall), their fronts set back from the sidewalk
        s = _slots(road, p.buildings_per_100m, rng)
        gap = rng.random(len(s)) < p.building_gap_prob
        wall = gap & (rng.random(len(s)) < 0.5)
        keep = ~gap | wall
        s, wall = s[keep], wall[keep]
        n = len(s)
        size = np.stack((rng.uniform(6, 16, n), rng.uniform(8, 16, n), rng.uniform(4, 16, n)), axis=1)
        size[wall] = np.stack((rng.uniform(6, 12, wall.sum()), np.full(wall.sum(), 0.3),
                               rng.uniform(1.0, 2.5, wall.sum())), axis=1)
        setback = np.where(wall, 0.3, rng.uniform(0.5, 4.0, n))
        lateral = side * (w + PARKING_M + walk + setback + size[:, 1] / 2)
        xy, heading, ground = _place(road, terrain, s, lateral)
        ground = _footprint_low(terrain, xy, heading, size, ground)
        ok = _off_road(road, xy, w + PARKING_M + walk)
        boxes.append(shapes.blocks(xy[ok], heading[ok], ground[ok], size[ok],
                                   np.where(wall, 0.45, rng.uniform(0.35, 0.65, n))[ok]))
        # poles at the kerb
        s = _slots(road, p.poles_per_100m, rng)
        xy, _, ground = _place(road, terrain, s, np.full(len(s), side * (w + PARKING_M + 0.3)))
        ok = _off_road(road, xy, w + 1.0)
        n = ok.sum()
        cylinders.append(shapes.poles(xy[ok], ground[ok], rng.uniform(0.08, 0.18, n), rng.uniform(4, 8, n),
                                      np.full(n, 0.6)))
        # trees at the back of the sidewalk
        s = _slots(road, p.trees_per_100m, rng)
        xy, _, ground = _place(road, terrain, s, np.full(len(s), side * (w + PARKING_M + walk - 0.4)))
        ok = _off_road(road, xy, w + 1.5)
        n = ok.sum()
        trunk = rng.uniform(2.0, 3.5, n)
        cylinders.append(shapes.poles(xy[ok], ground[ok], rng.uniform(0.15, 0.35, n), trunk + 0.5, np.full(n, 0.3)))
        crowns.append(shapes.canopies(xy[ok], ground[ok], trunk, rng.uniform(1.5, 3.5, n), np.full(n, 0.22)))
        # parked cars in the parking strip, some facing either way
        s = _slots(road, p.parked_cars_per_100m, rng)
        xy, heading, ground = _place(road, terrain, s, np.full(len(s), side * (w + PARKING_M / 2)))
        ok = _off_road(road, xy, w + 0.5)
        n = ok.sum()
        yaw = heading[ok] + np.pi * (rng.random(n) < 0.3)
        boxes.append(shapes.cars(xy[ok], yaw, ground[ok], rng.uniform(0.4, 0.9, n)))
    return [concat(boxes), concat(cylinders), concat(crowns)]
