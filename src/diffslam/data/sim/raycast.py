"""Vectorised ray casting of one sweep against the terrain height field and the scene's primitives.

Rays are the H x W pixels of a range image, flattened row-major: `dirs` (H*W, 3) unit world directions from
one `origin` (3,) (the sensor position). Primitives are culled per pixel window: each primitive's bounding
sphere, seen from the sensor, covers a window of rows (beam elevations) and columns (azimuths); only the
(ray, primitive) pairs inside windows are intersected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.data.sim.primitives import Shape
from diffslam.data.sim.terrain import Terrain


@dataclass
class Hits:
    """Per-ray nearest hit: `t` (R,) metres (inf where none), `label` (R,) int8, `albedo` and `cos` (R,)."""

    t: np.ndarray
    label: np.ndarray
    albedo: np.ndarray
    cos: np.ndarray

    @classmethod
    def none(cls, n: int) -> Hits:
        return cls(np.full(n, np.inf), np.full(n, -1, np.int8), np.zeros(n), np.zeros(n))

    def merge(self, other: Hits) -> Hits:
        """The nearer of two hit sets, ray by ray."""
        near = other.t < self.t
        return Hits(*(np.where(near, b, a) for a, b in
                      zip((self.t, self.label, self.albedo, self.cos), (other.t, other.label, other.albedo, other.cos),
                          strict=True)))


def cast_terrain(origin: np.ndarray, dirs: np.ndarray, terrain: Terrain, t_limit: np.ndarray,
                 iterations: int = 48, tol: float = 2e-3) -> tuple[np.ndarray, np.ndarray]:
    """(t, cos): first crossing of each ray with the height field before `t_limit` (R,), inf where none.

    Marches with the largest step that cannot cross the surface: with |grad h| <= L, a ray at height g above
    the terrain needs at least g / (L |d_xy| - d_z) metres to reach it. Rays climbing faster than L never hit.
    """
    n = len(dirs)
    lip = terrain.max_slope + 1e-6
    t = np.zeros(n)
    rate = lip * np.linalg.norm(dirs[:, :2], axis=1) - dirs[:, 2]
    active = np.flatnonzero(rate > 0)
    done = np.zeros(n, dtype=bool)
    for _ in range(iterations):
        if not len(active):
            break
        p = origin + t[active, None] * dirs[active]
        g = p[:, 2] - terrain.height(p[:, 0], p[:, 1])
        hit = g < tol
        done[active[hit]] = True
        t[active] += np.maximum(g, 0) / rate[active]
        keep = ~hit & (t[active] < t_limit[active])
        active = active[keep]
    # rays still marching after the last iteration are grazing ones whose remaining gap is tiny or that miss
    p = origin + t[active, None] * dirs[active]
    done[active[p[:, 2] - terrain.height(p[:, 0], p[:, 1]) < 10 * tol]] = True
    done &= t < t_limit
    hit_t = np.where(done, t, np.inf)
    p = origin + np.where(done, t, 0)[:, None] * dirs
    gx, gy = terrain.gradient(p[:, 0], p[:, 1])
    normal = np.stack((-gx, -gy, np.ones_like(gx)), axis=1)
    cos = np.abs((normal * dirs).sum(1)) / np.linalg.norm(normal, axis=1)
    return hit_t, cos


def _windows(centre_s: np.ndarray, radius: np.ndarray, elevation: np.ndarray, width: int):
    """Row and column windows (r0, nr, c0, nc) of bounding spheres, centres (M, 3) in the sensor frame."""
    dist = np.linalg.norm(centre_s, axis=1)
    inside = dist <= radius * 1.05 + 0.5
    half = np.arcsin(np.clip(radius / np.maximum(dist, 1e-9), 0, 1)) + 2 * np.pi / width
    el = np.arcsin(np.clip(centre_s[:, 2] / np.maximum(dist, 1e-9), -1, 1))
    az = np.arctan2(centre_s[:, 1], centre_s[:, 0])
    spacing = np.abs(np.diff(elevation)).max() if len(elevation) > 1 else 0.0
    # rows: beams whose elevation lies within [el - half, el + half] (elevation is descending by row)
    desc = -elevation
    r0 = np.searchsorted(desc, -(el + half + spacing / 2), side="left")
    r1 = np.searchsorted(desc, -(el - half - spacing / 2), side="right")
    half_az = np.minimum(half / np.maximum(np.cos(np.abs(el) + half), 0.05), np.pi)
    c0 = np.floor((1.0 - (az + half_az) / np.pi) * 0.5 * width).astype(np.int64)
    c1 = np.floor((1.0 - (az - half_az) / np.pi) * 0.5 * width).astype(np.int64)
    nc = np.minimum(c1 - c0 + 1, width)
    r0 = np.where(inside, 0, r0)
    r1 = np.where(inside, len(elevation), r1)
    nc = np.where(inside, width, nc)
    return r0, np.maximum(r1 - r0, 0), c0, nc


def cast_shapes(origin: np.ndarray, rot: np.ndarray, dirs: np.ndarray, groups: list[Shape], elevation: np.ndarray,
                width: int, max_range: float) -> Hits:
    """Nearest hit of each ray among the primitive `groups` (each Boxes, Cylinders or Ellipsoids).

    `rot` (3, 3) sensor-to-world rotation, `elevation` (H,) beam elevations in radians (row 0 the top beam);
    primitives farther than `max_range` plus their radius are skipped.
    """
    n = len(dirs)
    best = Hits.none(n)
    for group in groups:
        if not len(group.label):
            continue
        radius = group.radius()
        centre_s = (group.centre - origin) @ rot
        near = np.flatnonzero(np.linalg.norm(centre_s, axis=1) < max_range + radius)
        if not len(near):
            continue
        r0, nr, c0, nc = _windows(centre_s[near], radius[near], elevation, width)
        count = nr * nc
        prim = np.repeat(near, count)
        k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        nr_rep = np.repeat(np.maximum(nr, 1), count)
        row = np.repeat(r0, count) + k % nr_rep
        col = (np.repeat(c0, count) + k // nr_rep) % width
        ray = row * width + col
        t, cos = group.intersect(origin, dirs[ray], prim)
        hit = np.isfinite(t)
        ray, prim, t, cos = ray[hit], prim[hit], t[hit], cos[hit]
        order = np.lexsort((t, ray))
        first = order[np.r_[True, ray[order][1:] != ray[order][:-1]]] if len(order) else order
        found = Hits.none(n)
        idx = ray[first]
        found.t[idx], found.cos[idx] = t[first], cos[first]
        found.label[idx] = group.label[prim[first]]
        found.albedo[idx] = group.albedo[prim[first]]
        best = best.merge(found)
    return best
