"""The spinning-LiDAR sensor model: one sweep of paired range images (static scene, and with the actors).

A sweep casts every pixel's ray once against the terrain and static primitives, and against the actors; the
dynamic image keeps the nearer hit, the static image the static one. Then each image independently gets
Gaussian range noise and return dropout, returns outside [min_range, max_range] are dropped, and an
intensity is formed from the surface albedo and the incidence angle. Motion within a sweep is not modelled
(every pixel is taken at the sweep's pose).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from diffslam.config.data import SensorParams
from diffslam.data.frame import DYNAMIC, GROUND, UNLABELLED
from diffslam.data.projection import SphericalProjection
from diffslam.data.sim.ground import Ground
from diffslam.data.sim.raycast import Hits, cast_shapes, cast_terrain

ROAD_ALBEDO = 0.12
TERRAIN_ALBEDO = 0.32


def projection_of(sensor: SensorParams) -> SphericalProjection:
    """The beam model of `sensor`: beams equally spaced over its vertical field of view."""
    return SphericalProjection.uniform(sensor.beams, sensor.fov_up_deg, sensor.fov_down_deg, sensor.width)


@dataclass
class Lidar:
    """A sensor with its ray directions (H*W, 3) in its own frame, row-major over the range image."""

    params: SensorParams

    def __post_init__(self) -> None:
        self.projection = projection_of(self.params)
        self.dirs = self.projection.ray_directions(torch.zeros((), dtype=torch.float64)).reshape(-1, 3).numpy()
        self.elevation = np.deg2rad(np.asarray(self.projection.elevation_deg))

    @property
    def shape(self) -> tuple[int, int]:
        return self.projection.height, self.projection.width

    def sweep(self, pose: np.ndarray, ground: Ground, static: list, actors: list, rng: np.random.Generator,
              actor_speeds: list[np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(dynamic (H, W, 5), static (H, W, 5), labels (H, W) int8, rel_speed (H, W) float32) of one sweep from
        `pose` (4, 4). `rel_speed` is the speed (m/s) relative to the sensor of the actor each dynamic return hit,
        from `actor_speeds` (one array per actor group, see `cast_shapes`); NaN elsewhere."""
        rot, origin = pose[:3, :3], pose[:3, 3]
        dirs = self.dirs @ rot.T
        p = self.params
        scene = cast_shapes(origin, rot, dirs, static, self.elevation, p.width, p.max_range)
        t_ground, cos_ground = cast_terrain(origin, dirs, ground.field, np.minimum(scene.t, p.max_range + 1.0))
        on_ground = t_ground < scene.t
        xy = origin[:2] + np.where(on_ground, t_ground, 0)[:, None] * dirs[:, :2]
        on_road = ground.is_road(xy)
        scene = scene.merge(Hits(np.where(on_ground, t_ground, np.inf), np.full(len(dirs), GROUND, np.int8),
                                 np.where(on_road, ROAD_ALBEDO, TERRAIN_ALBEDO), cos_ground,
                                 np.full(len(dirs), np.nan)))
        moving = cast_shapes(origin, rot, dirs, actors, self.elevation, p.width, p.max_range, actor_speeds)
        dynamic = scene.merge(moving)
        dyn_img, dyn_valid = self._image(dynamic, rng)
        sta_img, _ = self._image(scene, rng)
        labels = np.where(dyn_valid, dynamic.label, UNLABELLED).astype(np.int8)
        speed = np.where(dyn_valid & (labels == DYNAMIC), dynamic.speed, np.nan).astype(np.float32)
        h, w = self.shape
        return dyn_img.reshape(h, w, 5), sta_img.reshape(h, w, 5), labels.reshape(h, w), speed.reshape(h, w)

    def _image(self, hits: Hits, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(R, 5) float32 x, y, z, range, intensity in the sensor frame and the (R,) mask of returns."""
        p = self.params
        rng_m = hits.t + rng.normal(0.0, p.range_noise_std, len(hits.t))
        valid = np.isfinite(hits.t) & (rng_m >= p.min_range) & (rng_m <= p.max_range)
        valid &= rng.random(len(hits.t)) >= p.dropout
        rng_m = np.where(valid, rng_m, 0.0)
        intensity = hits.albedo * (0.3 + 0.7 * hits.cos) * (1 + rng.normal(0, 0.05, len(hits.t)))
        intensity = np.where(valid, np.clip(intensity, 0, 1), 0.0)
        out = np.empty((len(hits.t), 5), np.float32)
        out[:, :3] = rng_m[:, None] * self.dirs
        out[:, 3] = rng_m
        out[:, 4] = intensity
        return out, valid
