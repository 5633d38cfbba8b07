"""The ego vehicle's drive: a smoothly varying speed along the road's right lane, slowed for bends as a driver
would, and 6-DoF sensor poses whose pitch and roll follow the ground under the wheels."""

from __future__ import annotations

import numpy as np

from diffslam.config.data import EgoParams
from diffslam.data.sim.road import Road
from diffslam.data.sim.terrain import Terrain

WHEELBASE_M = 2.8
TRACK_M = 1.6
BRAKE_MPS2 = 2.0
"""Deceleration of the ego vehicle before a bend (a gentle brake)."""
ACCEL_MPS2 = 1.5
"""Acceleration of the ego vehicle out of a bend."""


def speed_profile(frames: int, params: EgoParams, rng: np.random.Generator) -> np.ndarray:
    """(T,) speeds in m/s: two slow random sinusoids mapped into `speed_range`."""
    t = np.arange(frames) / params.rate_hz
    lo, hi = params.speed_range
    wave = sum(np.sin(2 * np.pi * t / rng.uniform(8, 30) + rng.uniform(0, 2 * np.pi)) for _ in range(2)) / 2
    return lo + (hi - lo) * 0.5 * (1 + wave)


def arc_lengths(speeds: np.ndarray, rate_hz: float) -> np.ndarray:
    """(T,) distance driven (metres) at each sweep, starting at 0."""
    return np.concatenate(([0.0], np.cumsum(0.5 * (speeds[1:] + speeds[:-1]) / rate_hz)))


def curve_limited_arc(road: Road, speeds: np.ndarray, params: EgoParams) -> np.ndarray:
    """(T,) distance driven (metres) at each sweep by a driver who follows `speeds` (T,) m/s but keeps the lateral
    acceleration v^2 |kappa| within `params.max_lateral_accel`: braking at BRAKE_MPS2 early enough for each bend,
    accelerating out of it at ACCEL_MPS2 at most.

    Without it a 90-degree bend of 12 m radius is taken at 12 m/s: 57 deg/s of yaw, 6 degrees between 10 Hz
    sweeps and 1.2 g sideways, which no car does and which KISS-ICP's constant-velocity prediction cannot follow.
    """
    step = (road.s_max - road.s0) / (len(road.curvature) - 1)
    limit = np.sqrt(params.max_lateral_accel / np.maximum(np.abs(road.curvature), 1e-9))
    for i in range(len(limit) - 2, -1, -1):  # v(s)^2 <= v(s + ds)^2 + 2 a ds: braking distance before a bend
        limit[i] = min(limit[i], np.sqrt(limit[i + 1] ** 2 + 2 * BRAKE_MPS2 * step))
    arc = np.zeros(len(speeds))
    v_prev = speeds[0]
    for t in range(len(speeds) - 1):
        k = int(np.clip(round((arc[t] - road.s0) / step), 0, len(limit) - 1))
        v = min(speeds[t], limit[k], v_prev + ACCEL_MPS2 / params.rate_hz)
        arc[t + 1] = arc[t] + v / params.rate_hz
        v_prev = v
    return arc


def rotation(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """(..., 3, 3) Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    return np.stack(
        (
            np.stack((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr), -1),
            np.stack((sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr), -1),
            np.stack((-sp, cp * sr, cp * cr), -1),
        ),
        -2,
    )


def vehicle_poses(road: Road, terrain: Terrain, s: np.ndarray, lateral: float, height: float) -> np.ndarray:
    """(T, 4, 4) sensor-to-world poses of a vehicle at arc lengths `s`, `lateral` metres left of the centreline,
    sensor `height` metres above the ground along the vehicle's up axis."""
    xy, yaw = road.pose2d(s, lateral)
    fwd = np.stack((np.cos(yaw), np.sin(yaw)), -1)
    left = np.stack((-np.sin(yaw), np.cos(yaw)), -1)

    def h(p: np.ndarray) -> np.ndarray:
        return terrain.height(p[:, 0], p[:, 1])

    front, back = h(xy + fwd * WHEELBASE_M / 2), h(xy - fwd * WHEELBASE_M / 2)
    lside, rside = h(xy + left * TRACK_M / 2), h(xy - left * TRACK_M / 2)
    pitch = -np.arctan2(front - back, WHEELBASE_M)
    roll = np.arctan2(lside - rside, TRACK_M)
    rot = rotation(yaw, pitch, roll)
    ground = np.concatenate((xy, (0.25 * (front + back + lside + rside))[:, None]), axis=1)
    poses = np.tile(np.eye(4), (len(s), 1, 1))
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = ground + rot[:, :, 2] * height
    return poses
