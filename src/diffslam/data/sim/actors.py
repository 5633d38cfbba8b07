"""Dynamic actors on their own paths: oncoming cars, a lead and a following car in the ego lane, pedestrians
walking along both sidewalks. `Actors.at(time, ego_s)` places them at one sweep's time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.config.data import SceneParams
from diffslam.data.frame import DYNAMIC
from diffslam.data.sim import shapes
from diffslam.data.sim.primitives import Boxes, Cylinders, Ellipsoids, concat, empty
from diffslam.data.sim.road import Road
from diffslam.data.sim.scene import PARKING_M
from diffslam.data.sim.terrain import Terrain


@dataclass(frozen=True)
class Actors:
    """Actors moving along the road: arc length s(t) = s0 + speed * t, lateral offset fixed (metres, m/s).

    `follows_ego` actors ride at s(t) = ego_s(t) + s0 + gap_amp * sin(gap_rate * t + phase) instead.
    Cars face along +s when speed >= 0, else backwards.
    """

    road: Road
    terrain: Terrain
    is_car: np.ndarray
    s0: np.ndarray
    speed: np.ndarray
    lateral: np.ndarray
    follows_ego: np.ndarray
    gap_amp: np.ndarray
    gap_rate: np.ndarray
    phase: np.ndarray
    albedo: np.ndarray

    @classmethod
    def random(cls, road: Road, terrain: Terrain, p: SceneParams, duration_s: float,
               rng: np.random.Generator) -> Actors:
        w = p.road_half_width
        length = road.s_max - road.s0
        cols: dict[str, list] = {k: [] for k in ("is_car", "s0", "speed", "lateral", "follows_ego", "gap_amp",
                                                 "gap_rate", "phase", "albedo")}

        def add(n, is_car, s0, speed, lateral, follows=False, gap_amp=0.0, gap_rate=0.0, albedo=None):
            cols["is_car"].append(np.full(n, is_car))
            cols["s0"].append(np.broadcast_to(s0, n))
            cols["speed"].append(np.broadcast_to(speed, n))
            cols["lateral"].append(np.broadcast_to(lateral, n))
            cols["follows_ego"].append(np.full(n, follows))
            cols["gap_amp"].append(np.broadcast_to(gap_amp, n))
            cols["gap_rate"].append(np.broadcast_to(gap_rate, n))
            cols["phase"].append(rng.uniform(0, 2 * np.pi, n))
            cols["albedo"].append(rng.uniform(0.4, 0.9, n) if albedo is None else np.broadcast_to(albedo, n))

        # oncoming traffic in the left lane, spread so that cars keep arriving over the whole drive
        speed = rng.uniform(6, 13, rng.poisson(p.moving_cars_per_100m * (length + 13 * duration_s) / 100))
        add(len(speed), True, rng.uniform(road.s0, road.s_max + 13 * duration_s, len(speed)), -speed, w / 2)
        if p.lead_car:
            add(1, True, rng.uniform(14, 22), 0.0, -w / 2, True, rng.uniform(3, 6), rng.uniform(0.1, 0.3))
            add(1, True, -rng.uniform(14, 22), 0.0, -w / 2, True, rng.uniform(3, 6), rng.uniform(0.1, 0.3))
        n = rng.poisson(p.pedestrians_per_100m * length / 100)
        side = rng.choice([-1.0, 1.0], n)
        lateral = side * (w + PARKING_M + p.sidewalk_width * rng.uniform(0.3, 0.7, n))
        add(n, False, rng.uniform(road.s0, road.s_max, n), rng.uniform(0.8, 1.8, n) * rng.choice([-1, 1], n),
            lateral, albedo=rng.uniform(0.2, 0.4, n))
        arrays = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
        arrays["is_car"] = arrays["is_car"].astype(bool)
        arrays["follows_ego"] = arrays["follows_ego"].astype(bool)
        return cls(road, terrain, **arrays)

    def at(self, time_s: float, ego_s: float) -> list[Boxes | Cylinders | Ellipsoids]:
        """[Boxes (cars), Cylinders (pedestrians), Ellipsoids (none)] of the actors at `time_s`."""
        s = np.where(self.follows_ego, ego_s + self.s0 + self.gap_amp * np.sin(self.gap_rate * time_s + self.phase),
                     self.s0 + self.speed * time_s)
        on_road = (s > self.road.s0 + 3) & (s < self.road.s_max - 3)
        xy, heading = self.road.pose2d(s, self.lateral)
        ground = self.terrain.height(xy[:, 0], xy[:, 1])
        car, ped = on_road & self.is_car, on_road & ~self.is_car
        yaw = heading + np.pi * (self.speed < 0)
        boxes = shapes.cars(xy[car], yaw[car], ground[car], self.albedo[car], DYNAMIC) if car.any() else empty(Boxes)
        people = shapes.pedestrians(xy[ped], ground[ped], self.albedo[ped]) if ped.any() else empty(Cylinders)
        return [concat([boxes]), people, empty(Ellipsoids)]
