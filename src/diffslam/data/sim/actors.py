"""Dynamic actors on their own paths: oncoming traffic, a lead and a following vehicle in the ego lane, a platoon
driving with the ego in the lane beside it, parked cars (movable, so dynamic by DSLR's convention) and
pedestrians on both sidewalks. `Actors.at(time, ego_s, ego_speed)` places them at one sweep's time.

The traffic that fools scan matching is the one that moves with the sensor: a vehicle 3-15 m beside or ahead of
the ego at its speed looks static in the sensor frame and pulls a registration towards "no motion". Each
primitive carries its actor's speed relative to the ego (m/s), so that the benchmark can say how much of what
the sensor sees is such co-moving structure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.config.data import SceneParams
from diffslam.data.frame import DYNAMIC
from diffslam.data.sim import shapes
from diffslam.data.sim.primitives import Boxes, Cylinders, Ellipsoids, concat, empty
from diffslam.data.sim.road import Road
from diffslam.data.sim.scene import PARKING_M, OpenStretches, parked_slots
from diffslam.data.sim.terrain import Terrain

CAR, TRUCK, PEDESTRIAN = 0, 1, 2
CAR_LENGTH_M = 4.4


def lane_width(p: SceneParams) -> float:
    """Width (m) of one driving lane."""
    return p.road_half_width / p.lanes_per_side


def ego_lateral(p: SceneParams) -> float:
    """Lateral offset (m, left positive) of the ego lane's centre: lane `ego_lane` of the right side (0 the
    innermost; clipped to the lanes there are)."""
    return -lane_width(p) * (min(p.ego_lane, p.lanes_per_side - 1) + 0.5)


@dataclass(frozen=True)
class Actors:
    """Actors moving along the road: arc length s(t) = s0 + speed * t, lateral offset fixed (metres, m/s).

    `follows_ego` actors ride at s(t) = ego_s(t) + s0 + gap_amp * sin(gap_rate * t + phase) instead, so their
    speed relative to the ego is at most gap_amp * gap_rate. Vehicles face along +s unless `backwards`;
    `length` and `height` (m) size the trucks and buses.
    """

    road: Road
    terrain: Terrain
    kind: np.ndarray
    s0: np.ndarray
    speed: np.ndarray
    lateral: np.ndarray
    follows_ego: np.ndarray
    gap_amp: np.ndarray
    gap_rate: np.ndarray
    phase: np.ndarray
    backwards: np.ndarray
    length: np.ndarray
    height: np.ndarray
    albedo: np.ndarray

    @classmethod
    def random(cls, road: Road, terrain: Terrain, p: SceneParams, duration_s: float, open_road: OpenStretches,
               rng: np.random.Generator) -> Actors:
        w, lane = p.road_half_width, lane_width(p)
        length = road.s_max - road.s0
        cols: dict[str, list] = {k: [] for k in ("kind", "s0", "speed", "lateral", "follows_ego", "gap_amp",
                                                 "gap_rate", "phase", "backwards", "length", "height", "albedo")}

        def add(n, kind, s0, speed, lateral, follows=False, gap_amp=0.0, gap_rate=0.0, backwards=False,
                albedo=None, sizes=None):
            kind = np.broadcast_to(kind, n)
            truck = kind == TRUCK
            sizes = vehicle_lengths(kind) if sizes is None else sizes
            cols["kind"].append(kind)
            cols["s0"].append(np.broadcast_to(s0, n))
            cols["speed"].append(np.broadcast_to(speed, n))
            cols["lateral"].append(np.broadcast_to(lateral, n))
            cols["follows_ego"].append(np.full(n, follows))
            cols["gap_amp"].append(np.broadcast_to(gap_amp, n))
            cols["gap_rate"].append(np.broadcast_to(gap_rate, n))
            cols["phase"].append(rng.uniform(0, 2 * np.pi, n))
            cols["backwards"].append(np.broadcast_to(backwards, n))
            cols["length"].append(sizes)
            cols["height"].append(np.where(truck, rng.uniform(3.0, 3.8, n), 1.55))
            cols["albedo"].append(rng.uniform(0.4, 0.9, n) if albedo is None else np.broadcast_to(albedo, n))

        def vehicle_kinds(n):
            return np.where(rng.random(n) < p.truck_share, TRUCK, CAR)

        def vehicle_lengths(kind):
            return np.where(kind == TRUCK, rng.uniform(7.0, 12.0, len(kind)), CAR_LENGTH_M)

        # oncoming traffic in the left lanes, spread so that vehicles keep arriving over the whole drive
        speed = rng.uniform(6, 13, rng.poisson(p.moving_cars_per_100m * (length + 13 * duration_s) / 100))
        n = len(speed)
        add(n, vehicle_kinds(n), rng.uniform(road.s0, road.s_max + 13 * duration_s, n), -speed,
            lane * (rng.integers(0, p.lanes_per_side, n) + 0.5), backwards=True)
        ego = ego_lateral(p)
        if p.lead_car:  # bumper-to-bumper gap g, breathing by up to 0.2-0.4 g as a queue does
            for sign in (1.0, -1.0):
                kind = vehicle_kinds(1)
                size = vehicle_lengths(kind)
                gap = rng.uniform(*p.lead_gap_m)
                add(1, kind, sign * (CAR_LENGTH_M / 2 + size / 2 + gap), 0.0, ego, True,
                    min(rng.uniform(0.2, 0.4) * gap, 5.0), rng.uniform(0.1, 0.3), sizes=size)
        for beside in (ego - lane, ego + lane):
            if not p.platoon_vehicles or not -w < beside < 0:
                continue
            # a platoon in a same-direction lane beside the ego's, bumper-to-bumper gaps of 3-6 m, its nearest
            # 3-15 m away
            kinds = vehicle_kinds(p.platoon_vehicles)
            sizes = vehicle_lengths(kinds)
            start = rng.uniform(-15.0, 3.0)
            offsets = start + np.concatenate(([0.0], np.cumsum(sizes[:-1] / 2 + sizes[1:] / 2
                                                               + rng.uniform(3, 6, len(sizes) - 1))))
            add(len(kinds), kinds, offsets, 0.0, beside, True, rng.uniform(0.5, 1.0, len(kinds)),
                rng.uniform(0.1, 0.4, len(kinds)), sizes=sizes)
        if p.parked_cars_dynamic:
            s, lateral, flip = parked_slots(road, p, open_road, rng)
            add(len(s), CAR, s, 0.0, lateral, backwards=flip)
        n = rng.poisson(p.pedestrians_per_100m * length / 100)
        side = rng.choice([-1.0, 1.0], n)
        lateral = side * (w + PARKING_M + p.sidewalk_width * rng.uniform(0.3, 0.7, n))
        add(n, PEDESTRIAN, rng.uniform(road.s0, road.s_max, n), rng.uniform(0.8, 1.8, n) * rng.choice([-1, 1], n),
            lateral, albedo=rng.uniform(0.2, 0.4, n))
        arrays = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
        for key in ("follows_ego", "backwards"):
            arrays[key] = arrays[key].astype(bool)
        arrays["kind"] = arrays["kind"].astype(np.int8)
        return cls(road, terrain, **arrays)

    def relative_speed(self, time_s: float, ego_s: float, ego_speed: float) -> np.ndarray:
        """(A,) each actor's planar speed relative to the ego vehicle (m/s) at `time_s`, the ego at arc length
        `ego_s` driving at `ego_speed` (m/s) along the road."""
        s = self.arc(time_s, ego_s)
        rate = np.where(self.follows_ego, ego_speed + self.gap_amp * self.gap_rate
                        * np.cos(self.gap_rate * time_s + self.phase), self.speed)
        _, heading = self.road.pose2d(s)
        _, ego_heading = self.road.pose2d(np.asarray(ego_s))
        v = rate[:, None] * np.stack((np.cos(heading), np.sin(heading)), 1)
        v_ego = ego_speed * np.array([np.cos(ego_heading), np.sin(ego_heading)])
        return np.linalg.norm(v - v_ego, axis=1)

    def arc(self, time_s: float, ego_s: float) -> np.ndarray:
        """(A,) arc length (m) of every actor at `time_s`, the ego at `ego_s`."""
        return np.where(self.follows_ego, ego_s + self.s0 + self.gap_amp * np.sin(self.gap_rate * time_s + self.phase),
                        self.s0 + self.speed * time_s)

    def at(self, time_s: float, ego_s: float, ego_speed: float) -> tuple[list, list[np.ndarray]]:
        """([Boxes (cars, trucks), Cylinders (pedestrians), Ellipsoids (none)] of the actors at `time_s`, and per
        group the (len(group),) speed of each primitive relative to the ego, m/s)."""
        s = self.arc(time_s, ego_s)
        on_road = (s > self.road.s0 + 3) & (s < self.road.s_max - 3)
        xy, heading = self.road.pose2d(s, self.lateral)
        ground = self.terrain.height(xy[:, 0], xy[:, 1])
        rel = self.relative_speed(time_s, ego_s, ego_speed)
        yaw = heading + np.pi * self.backwards
        car, truck, ped = (on_road & (self.kind == k) for k in (CAR, TRUCK, PEDESTRIAN))
        boxes, box_speed = [empty(Boxes)], [np.zeros(0)]
        if car.any():
            boxes.append(shapes.cars(xy[car], yaw[car], ground[car], self.albedo[car], DYNAMIC))
            box_speed.append(np.tile(rel[car], 2))
        if truck.any():
            boxes.append(shapes.trucks(xy[truck], yaw[truck], ground[truck], self.length[truck], self.height[truck],
                                       self.albedo[truck], DYNAMIC))
            box_speed.append(np.tile(rel[truck], 2))
        people = shapes.pedestrians(xy[ped], ground[ped], self.albedo[ped]) if ped.any() else empty(Cylinders)
        groups = [concat(boxes), people, empty(Ellipsoids)]
        return groups, [np.concatenate(box_speed), rel[ped], np.zeros(0)]

