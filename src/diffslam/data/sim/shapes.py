"""Builders of the scene's objects out of primitives: buildings, walls, poles, trees, cars, pedestrians.

Every builder takes arrays (one entry per object) of world positions `xy` (N, 2), headings `yaw` (N,) and
the terrain height `ground` (N,) under each, so objects stand on the terrain (bases sunk a little below it so
that slopes leave no gap). Sizes are metres.
"""

from __future__ import annotations

import numpy as np

from diffslam.data.frame import DYNAMIC, STATIC
from diffslam.data.sim.primitives import Boxes, Cylinders, Ellipsoids

SINK_M = 0.6
"""How far object bases reach below the terrain at their centre."""


def _labels(n: int, label: int) -> np.ndarray:
    return np.full(n, label, dtype=np.int8)


def blocks(xy, yaw, ground, size, albedo) -> Boxes:
    """Buildings or walls: `size` (N, 3) length along yaw, depth, height above ground."""
    size = np.asarray(size, dtype=float)
    half = np.stack((size[:, 0] / 2, size[:, 1] / 2, (size[:, 2] + SINK_M) / 2), axis=1)
    centre = np.concatenate((xy, (ground - SINK_M + half[:, 2])[:, None]), axis=1)
    return Boxes(centre, half, np.asarray(yaw, float), _labels(len(xy), STATIC), np.asarray(albedo, float))


def cars(xy, yaw, ground, albedo, label: int = STATIC) -> Boxes:
    """Cars as two boxes each: a body 4.4 x 1.8 from 0.3 m to 1.1 m above ground, a cabin 2.4 x 1.6 to 1.55 m."""
    n = len(xy)
    body = np.tile([2.2, 0.9, 0.4], (n, 1))
    cabin = np.tile([1.2, 0.8, 0.225], (n, 1))
    back = np.stack((np.cos(yaw), np.sin(yaw)), axis=1) * -0.3
    centre = np.concatenate(
        (np.concatenate((xy, (ground + 0.7)[:, None]), 1), np.concatenate((xy + back, (ground + 1.325)[:, None]), 1))
    )
    return Boxes(centre, np.concatenate((body, cabin)), np.concatenate((yaw, yaw)),
                 _labels(2 * n, label), np.concatenate((albedo, albedo)))


TRUCK_WIDTH_M = 2.5
CAB_LENGTH_M = 2.3
CAB_HEIGHT_M = 2.9


def trucks(xy, yaw, ground, length, height, albedo, label: int = DYNAMIC) -> Boxes:
    """Trucks and buses as two boxes each, 2.5 m wide: a cab 2.3 m long from 0.4 m to 2.9 m above ground at the
    front, and a body of the remaining `length` (N,) less a 0.2 m gap from 0.5 m up to `height` (N,) behind it;
    `xy` is the centre of the whole vehicle. A bus is a body as tall as the cab or taller right behind it."""
    length, height = np.asarray(length, float), np.asarray(height, float)
    n = len(xy)
    fwd = np.stack((np.cos(yaw), np.sin(yaw)), axis=1)
    body_len = length - CAB_LENGTH_M - 0.2
    cab_xy = xy + fwd * (length / 2 - CAB_LENGTH_M / 2)[:, None]
    body_xy = xy - fwd * (length / 2 - body_len / 2)[:, None]
    cab = np.stack((np.full(n, CAB_LENGTH_M / 2), np.full(n, TRUCK_WIDTH_M / 2),
                    np.full(n, (CAB_HEIGHT_M - 0.4) / 2)), 1)
    body = np.stack((body_len / 2, np.full(n, TRUCK_WIDTH_M / 2), (height - 0.5) / 2), 1)
    centre = np.concatenate((np.concatenate((cab_xy, (ground + 0.4 + cab[:, 2])[:, None]), 1),
                             np.concatenate((body_xy, (ground + 0.5 + body[:, 2])[:, None]), 1)))
    return Boxes(centre, np.concatenate((cab, body)), np.concatenate((yaw, yaw)), _labels(2 * n, label),
                 np.concatenate((albedo, albedo)))


def poles(xy, ground, radius, height, albedo, label: int = STATIC) -> Cylinders:
    """Poles, trunks or pedestrians: vertical cylinders from below the ground up to `height` above it."""
    return Cylinders(np.asarray(xy, float), np.asarray(radius, float), ground - SINK_M, ground + height,
                     _labels(len(xy), label), np.asarray(albedo, float))


def canopies(xy, ground, trunk_height, radius, albedo) -> Ellipsoids:
    """Tree crowns: ellipsoids of horizontal `radius`, 0.8 of it vertically, sitting on the trunk top."""
    radius = np.asarray(radius, float)
    centre = np.concatenate((xy, (ground + trunk_height + 0.6 * radius)[:, None]), axis=1)
    radii = np.stack((radius, radius, 0.8 * radius), axis=1)
    return Ellipsoids(centre, radii, _labels(len(xy), STATIC), np.asarray(albedo, float))


def bushes(xy, ground, radius, height, albedo) -> Ellipsoids:
    """Bushes: ellipsoids of horizontal `radius` and vertical semi-axis `height` / 2 (N,), sunk a tenth of
    their height into the ground."""
    radius, height = np.asarray(radius, float), np.asarray(height, float)
    centre = np.concatenate((xy, (ground + 0.4 * height)[:, None]), axis=1)
    radii = np.stack((radius, radius, height / 2), axis=1)
    return Ellipsoids(centre, radii, _labels(len(xy), STATIC), np.asarray(albedo, float))


def pedestrians(xy, ground, albedo) -> Cylinders:
    """Pedestrians as cylinders of radius 0.3 m and height 1.75 m."""
    n = len(xy)
    return poles(xy, ground, np.full(n, 0.3), np.full(n, 1.75), albedo, DYNAMIC)
