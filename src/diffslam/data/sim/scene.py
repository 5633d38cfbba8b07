"""The static scene along the road: buildings or walls, poles, trees and parked cars on both sides, except on
open stretches (open road: no buildings, walls or parked cars; some trees and the poles remain, bushes dot the land),
where what the sensor sees of the static world is little more than the ground, trunks and bushes.

Objects stand on the ground field (terrain plus the road's cross-section): poles, trees and pedestrians on the
raised sidewalk, parked cars in the parking strip, buildings on their lowest ground behind the sidewalk.

Cross-section of the road (lateral offsets from the centreline, metres, mirrored on the left): driving lanes
in [0, w] (w = road_half_width), a parking strip [w, w + 2], a sidewalk [w + 2, w + 2 + sidewalk], then
buildings set back 0.5-4 m further. Objects are spaced along the road at the densities of `SceneParams`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.config.data import SceneParams
from diffslam.data.frame import STATIC
from diffslam.data.sim import shapes
from diffslam.data.sim.primitives import Boxes, Cylinders, Ellipsoids, concat
from diffslam.data.sim.road import Road
from diffslam.data.sim.terrain import Terrain

PARKING_M = 2.0
"""Width of the parking strip beside the lanes."""


@dataclass(frozen=True)
class OpenStretches:
    """Intervals [start, stop) of arc length (m) where the road runs through open land."""

    start: np.ndarray
    stop: np.ndarray

    @classmethod
    def random(cls, road: Road, share: float, rng: np.random.Generator) -> OpenStretches:
        """Built-up and open stretches in turn along the whole road, open ones 40-100 m long and `share` of
        the length on average (the built-up ones' mean length follows from it); none when `share` is 0."""
        if share <= 0:
            return cls(np.zeros(0), np.zeros(0))
        built_mean = 70.0 * (1 - share) / share
        starts, stops = [], []
        s = road.s0 - rng.uniform(0, built_mean + 70.0)
        while s < road.s_max:
            s += rng.uniform(0.5, 1.5) * built_mean
            length = rng.uniform(40.0, 100.0)
            starts.append(s)
            stops.append(s + length)
            s += length
        return cls(np.array(starts), np.array(stops))

    def contains(self, s: np.ndarray) -> np.ndarray:
        """(N,) bool: arc lengths `s` (N,) that lie on an open stretch."""
        s = np.asarray(s, dtype=float)
        i = np.searchsorted(self.start, s, side="right") - 1
        return (i >= 0) & (s < self.stop[np.maximum(i, 0)]) if len(self.start) else np.zeros(s.shape, bool)


def parked_slots(road: Road, p: SceneParams, open_road: OpenStretches,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s, lateral, backwards) of the parked cars of both sides: arc length and lateral offset (m) in the parking
    strip, and whether each faces against the traffic (30 %); none on open stretches or near another road part."""
    out: list[tuple] = []
    for side in (-1.0, 1.0):
        s = _slots(road, p.parked_cars_per_100m, rng)
        lateral = np.full(len(s), side * (p.road_half_width + PARKING_M / 2))
        xy, _ = road.pose2d(s, lateral)
        ok = _off_road(road, xy, p.road_half_width + 0.5) & ~open_road.contains(s)
        out.append((s[ok], lateral[ok], rng.random(int(ok.sum())) < 0.3))
    return tuple(np.concatenate(parts) for parts in zip(*out, strict=True))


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


def static_scene(road: Road, terrain: Terrain, p: SceneParams, open_road: OpenStretches,
                 rng: np.random.Generator) -> list:
    """[Boxes, Cylinders, Ellipsoids] of the whole static scene along `road` (parked cars only when they are
    not labelled dynamic: then they are actors, `diffslam.data.sim.actors`)."""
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
        ok = _off_road(road, xy, w + PARKING_M + walk) & ~open_road.contains(s)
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
        ok = _off_road(road, xy, w + 1.5) & (~open_road.contains(s) | (rng.random(len(s)) < p.open_tree_share))
        n = ok.sum()
        trunk = rng.uniform(2.0, 3.5, n)
        cylinders.append(shapes.poles(xy[ok], ground[ok], rng.uniform(0.15, 0.35, n), trunk + 0.5, np.full(n, 0.3)))
        crowns.append(shapes.canopies(xy[ok], ground[ok], trunk, rng.uniform(1.5, 3.5, n), np.full(n, 0.22)))
        # bushes scattered over the open land behind the sidewalk, 0.5-12 m back, on open stretches only
        s = _slots(road, p.bushes_per_100m, rng)
        back = w + PARKING_M + walk + rng.uniform(0.5, 12.0, len(s))
        xy, _, ground = _place(road, terrain, s, side * back)
        ok = _off_road(road, xy, w + PARKING_M + walk) & open_road.contains(s)
        n = ok.sum()
        crowns.append(shapes.bushes(xy[ok], ground[ok], rng.uniform(0.6, 1.6, n), rng.uniform(0.5, 1.2, n),
                                    np.full(n, 0.25)))
    if not p.parked_cars_dynamic:
        s, lateral, backwards = parked_slots(road, p, open_road, rng)
        xy, heading, ground = _place(road, terrain, s, lateral)
        boxes.append(shapes.cars(xy, heading + np.pi * backwards, ground, rng.uniform(0.4, 0.9, len(s)), STATIC))
    return [concat(boxes), concat(cylinders), concat(crowns)]
