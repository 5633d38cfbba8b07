"""Analytic scene primitives and their ray intersections: yawed boxes, vertical cylinders, ellipsoids.

Every primitive carries a label (GROUND/STATIC/DYNAMIC) and an albedo (the intensity it returns when hit
head-on). Intersections are vectorised over (ray, primitive) pairs: `origin` (3,) world metres, `dirs`
(P, 3) unit world directions, one primitive index per pair. Each returns (t, cos_incidence), t in metres
along the ray, inf where the pair does not hit (or the ray starts inside the primitive).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Boxes:
    """Boxes rotated by `yaw` about the vertical: centre (B, 3), half extents (B, 3), all metres."""

    centre: np.ndarray
    half: np.ndarray
    yaw: np.ndarray
    label: np.ndarray
    albedo: np.ndarray

    def radius(self) -> np.ndarray:
        return np.linalg.norm(self.half, axis=1)

    def azimuth_extent(self, origin: np.ndarray, rot: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(half width (M,) radians of the azimuths, in the sensor frame, that boxes `idx` cover around their
        centres' azimuths, surrounds (M,) bool: the sensor stands over the box's footprint, so it may cover any
        azimuth). From the 8 corners, which bound a convex box's azimuths seen from outside its footprint."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        c, s = np.cos(self.yaw[idx]), np.sin(self.yaw[idx])
        local = signs[None] * self.half[idx, None, :]
        world = np.stack((c[:, None] * local[..., 0] - s[:, None] * local[..., 1],
                          s[:, None] * local[..., 0] + c[:, None] * local[..., 1], local[..., 2]), -1)
        corners = (world + self.centre[idx, None, :] - origin) @ rot
        centre = (self.centre[idx] - origin) @ rot
        az_c = np.arctan2(centre[:, 1], centre[:, 0])
        rel = np.angle(np.exp(1j * (np.arctan2(corners[..., 1], corners[..., 0]) - az_c[:, None])))
        rel_o = origin[None, :2] - self.centre[idx, :2]
        u, v = c * rel_o[:, 0] + s * rel_o[:, 1], -s * rel_o[:, 0] + c * rel_o[:, 1]
        surrounds = (np.abs(u) < self.half[idx, 0] + 0.5) & (np.abs(v) < self.half[idx, 1] + 0.5)
        return np.abs(rel).max(axis=1), surrounds

    def intersect(self, origin: np.ndarray, dirs: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, s = np.cos(self.yaw[idx]), np.sin(self.yaw[idx])
        rx, ry = origin[0] - self.centre[idx, 0], origin[1] - self.centre[idx, 1]
        local_o = (c * rx + s * ry, -s * rx + c * ry, origin[2] - self.centre[idx, 2])
        local_d = (c * dirs[:, 0] + s * dirs[:, 1], -s * dirs[:, 0] + c * dirs[:, 1], dirs[:, 2])
        near, far = [], []
        with np.errstate(divide="ignore", invalid="ignore"):
            for axis in range(3):
                inv = 1.0 / np.where(np.abs(local_d[axis]) > 1e-12, local_d[axis], 1e-12)
                half = self.half[idx, axis]
                t1, t2 = (-half - local_o[axis]) * inv, (half - local_o[axis]) * inv
                near.append(np.minimum(t1, t2))
                far.append(np.maximum(t1, t2))
        t_near = np.maximum(np.maximum(near[0], near[1]), near[2])
        t_far = np.minimum(np.minimum(far[0], far[1]), far[2])
        hit = (t_near <= t_far) & (t_near > 0)
        cos = np.where(near[0] >= t_near, np.abs(local_d[0]),
                       np.where(near[1] >= t_near, np.abs(local_d[1]), np.abs(local_d[2])))
        return np.where(hit, t_near, np.inf), cos


@dataclass(frozen=True)
class Cylinders:
    """Vertical cylinders: axis at `xy` (C, 2), `radius` (C,), spanning heights `z0` to `z1` (C,), metres."""

    xy: np.ndarray
    radius_m: np.ndarray
    z0: np.ndarray
    z1: np.ndarray
    label: np.ndarray
    albedo: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        return np.concatenate((self.xy, (0.5 * (self.z0 + self.z1))[:, None]), axis=1)

    def radius(self) -> np.ndarray:
        return np.hypot(self.radius_m, 0.5 * (self.z1 - self.z0))

    def intersect(self, origin: np.ndarray, dirs: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ox, oy = origin[0] - self.xy[idx, 0], origin[1] - self.xy[idx, 1]
        dx, dy = dirs[:, 0], dirs[:, 1]
        a = np.maximum(dx * dx + dy * dy, 1e-12)
        b = 2 * (ox * dx + oy * dy)
        c = ox * ox + oy * oy - self.radius_m[idx] ** 2
        disc = b * b - 4 * a * c
        root = np.sqrt(np.maximum(disc, 0))
        t_in, t_out = (-b - root) / (2 * a), (-b + root) / (2 * a)
        dz = np.where(np.abs(dirs[:, 2]) > 1e-12, dirs[:, 2], 1e-12)
        tz1, tz2 = (self.z0[idx] - origin[2]) / dz, (self.z1[idx] - origin[2]) / dz
        tz_near, tz_far = np.minimum(tz1, tz2), np.maximum(tz1, tz2)
        t_near, t_far = np.maximum(t_in, tz_near), np.minimum(t_out, tz_far)
        hit = (disc > 0) & (t_near <= t_far) & (t_near > 0)
        side = t_in >= tz_near
        radial = ((ox + t_near * dx) * dx + (oy + t_near * dy) * dy) / np.maximum(self.radius_m[idx], 1e-6)
        cos = np.where(side, np.abs(radial), np.abs(dirs[:, 2]))
        return np.where(hit, t_near, np.inf), np.clip(cos, 0, 1)


@dataclass(frozen=True)
class Ellipsoids:
    """Axis-aligned ellipsoids (tree canopies): centre (E, 3), radii (E, 3), metres."""

    centre: np.ndarray
    radii: np.ndarray
    label: np.ndarray
    albedo: np.ndarray

    def radius(self) -> np.ndarray:
        return self.radii.max(axis=1)

    def intersect(self, origin: np.ndarray, dirs: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        radii = [self.radii[idx, k] for k in range(3)]
        o = [(origin[k] - self.centre[idx, k]) / radii[k] for k in range(3)]
        d = [dirs[:, k] / radii[k] for k in range(3)]
        a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        b = 2 * (o[0] * d[0] + o[1] * d[1] + o[2] * d[2])
        c = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - 1
        disc = b * b - 4 * a * c
        t = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)
        hit = (disc > 0) & (t > 0)
        normal = [(o[k] + t * d[k]) / radii[k] for k in range(3)]
        norm = np.maximum(np.sqrt(normal[0] ** 2 + normal[1] ** 2 + normal[2] ** 2), 1e-12)
        cos = np.abs(normal[0] * dirs[:, 0] + normal[1] * dirs[:, 1] + normal[2] * dirs[:, 2]) / norm
        return np.where(hit, t, np.inf), cos


Shape = Boxes | Cylinders | Ellipsoids


def concat(parts: list[Shape]) -> Shape:
    """Join primitives of one kind into one array set."""
    kind = type(parts[0])
    return kind(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(kind)))


def empty(kind: type[Shape]) -> Shape:
    """A primitive set of `kind` with no members."""
    widths = {"centre": 3, "half": 3, "radii": 3, "xy": 2}
    return kind(*(np.zeros((0, widths[f.name]) if f.name in widths else 0) for f in fields(kind)))
