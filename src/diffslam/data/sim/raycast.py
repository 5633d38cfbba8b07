"""Vectorised ray casting of one sweep against the terrain height field and the scene's primitives.

Rays are the H x W pixels of a range image, flattened row-major: `dirs` (H*W, 3) unit world directions from
one `origin` (3,) (the sensor position). Primitives are culled per pixel window: each primitive's bounding
sphere, seen from the sensor, covers a window of rows (beam elevations) and columns (azimuths); only the
(ray, primitive) pairs inside windows are intersected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.data.sim.primitives import Boxes, Shape
from diffslam.data.sim.terrain import HeightField

OVER_RELAXATION = 1.7
"""Marching step over the safe step: fewer iterations; overshoots are caught and refined."""


@dataclass
class Hits:
    """Per-ray nearest hit: `t` (R,) metres (inf where none), `label` (R,) int8, `albedo` and `cos` (R,), and
    `speed` (R,) the hit primitive's speed relative to the sensor (m/s; NaN where none was given)."""

    t: np.ndarray
    label: np.ndarray
    albedo: np.ndarray
    cos: np.ndarray
    speed: np.ndarray

    @classmethod
    def none(cls, n: int) -> Hits:
        return cls(np.full(n, np.inf), np.full(n, -1, np.int8), np.zeros(n), np.zeros(n), np.full(n, np.nan))

    def merge(self, other: Hits) -> Hits:
        """The nearer of two hit sets, ray by ray."""
        near = other.t < self.t
        mine = (self.t, self.label, self.albedo, self.cos, self.speed)
        theirs = (other.t, other.label, other.albedo, other.cos, other.speed)
        return Hits(*(np.where(near, b, a) for a, b in zip(mine, theirs, strict=True)))


def cast_terrain(origin: np.ndarray, dirs: np.ndarray, terrain: HeightField, t_limit: np.ndarray,
                 iterations: int = 48, tol: float = 2e-3) -> tuple[np.ndarray, np.ndarray]:
    """(t, cos): first crossing of each ray with the height field before `t_limit` (R,), inf where none.

    Marches with steps of OVER_RELAXATION times the largest step that cannot cross the surface (with
    |grad h| <= L, a ray at height g above the terrain needs at least g / (L |d_xy| - d_z) metres to reach it);
    a step that ends below the surface brackets the crossing, which regula falsi then refines. Rays climbing
    faster than L never hit.
    """
    n = len(dirs)
    lip = terrain.max_slope + 1e-6
    rate_all = lip * np.hypot(dirs[:, 0], dirs[:, 1]) - dirs[:, 2]
    idx = np.flatnonzero(rate_all > 0)
    dx, dy, dz, rate, limit = dirs[idx, 0], dirs[idx, 1], dirs[idx, 2], rate_all[idx], t_limit[idx]
    g0 = float(origin[2] - terrain.height(origin[0], origin[1]))
    t_prev, g_prev = np.zeros(len(idx)), np.full(len(idx), g0)
    t = OVER_RELAXATION * g0 / rate
    hit_t = np.full(n, np.inf)
    brackets = []
    for _ in range(iterations):
        if not len(idx):
            break
        g = origin[2] + t * dz - terrain.height(origin[0] + t * dx, origin[1] + t * dy)
        hit = np.abs(g) < tol
        hit_t[idx[hit]] = t[hit]
        crossed = g <= -tol
        brackets.append((idx[crossed], t_prev[crossed], g_prev[crossed], t[crossed], g[crossed]))
        t_prev, g_prev = t, g
        t = t + OVER_RELAXATION * np.maximum(g, 0) / rate
        keep = ~hit & ~crossed & (t < limit)
        idx, dx, dy, dz, rate, limit, t, t_prev, g_prev = (
            a[keep] for a in (idx, dx, dy, dz, rate, limit, t, t_prev, g_prev))
    # rays still marching after the last iteration are grazing ones whose remaining gap is tiny or that miss
    close = origin[2] + t * dz - terrain.height(origin[0] + t * dx, origin[1] + t * dy) < 10 * tol
    hit_t[idx[close]] = t[close]
    if brackets:
        b_idx, lo, g_lo, hi, g_hi = (np.concatenate(a) for a in zip(*brackets, strict=True))
        hit_t[b_idx] = _regula_falsi(origin, dirs[b_idx], terrain, lo, g_lo, hi, g_hi)
    hit_t[hit_t >= t_limit] = np.inf
    p = origin + np.where(np.isfinite(hit_t), hit_t, 0)[:, None] * dirs
    gx, gy = terrain.gradient(p[:, 0], p[:, 1])
    cos = np.abs(dirs[:, 2] - gx * dirs[:, 0] - gy * dirs[:, 1]) / np.sqrt(1 + gx * gx + gy * gy)
    return hit_t, cos


def _regula_falsi(origin, d, terrain, lo, g_lo, hi, g_hi, steps: int = 4) -> np.ndarray:
    """Refine crossings bracketed by heights above the terrain g_lo > 0 at t = lo and g_hi < 0 at t = hi."""
    for _ in range(steps):
        t = hi - g_hi * (hi - lo) / (g_hi - g_lo)
        p = origin + t[:, None] * d
        g = p[:, 2] - terrain.height(p[:, 0], p[:, 1])
        above = g > 0
        lo, g_lo = np.where(above, t, lo), np.where(above, g, g_lo)
        hi, g_hi = np.where(above, hi, t), np.where(above, g_hi, g)
    return hi - g_hi * (hi - lo) / (g_hi - g_lo)


def _windows(centre_s: np.ndarray, radius: np.ndarray, elevation: np.ndarray, width: int,
             azimuth_extent: tuple[np.ndarray, np.ndarray] | None = None):
    """Row and column windows (r0, nr, c0, nc) of bounding spheres, centres (M, 3) in the sensor frame.

    `azimuth_extent` (half widths, surrounds), where given, replaces the spheres' azimuth windows."""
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
    full_cols = inside
    if azimuth_extent is not None:
        half_az = np.minimum(azimuth_extent[0] + 2 * np.pi / width, np.pi)
        full_cols = azimuth_extent[1]
    c0 = np.floor((1.0 - (az + half_az) / np.pi) * 0.5 * width).astype(np.int64)
    c1 = np.floor((1.0 - (az - half_az) / np.pi) * 0.5 * width).astype(np.int64)
    nc = np.minimum(c1 - c0 + 1, width)
    r0 = np.where(inside, 0, r0)
    r1 = np.where(inside, len(elevation), r1)
    nc = np.where(full_cols, width, nc)
    return r0, np.maximum(r1 - r0, 0), c0, nc


def cast_shapes(origin: np.ndarray, rot: np.ndarray, dirs: np.ndarray, groups: list[Shape], elevation: np.ndarray,
                width: int, max_range: float, speeds: list[np.ndarray] | None = None) -> Hits:
    """Nearest hit of each ray among the primitive `groups` (each Boxes, Cylinders or Ellipsoids).

    `rot` (3, 3) sensor-to-world rotation, `elevation` (H,) beam elevations in radians (row 0 the top beam);
    primitives farther than `max_range` plus their radius are skipped. `speeds`, one (len(group),) array per
    group, gives each primitive's speed relative to the sensor (m/s), carried into the hits' `speed`.
    """
    n = len(dirs)
    best = Hits.none(n)
    for g, group in enumerate(groups):
        if not len(group.label):
            continue
        radius = group.radius()
        centre_s = (group.centre - origin) @ rot
        near = np.flatnonzero(np.linalg.norm(centre_s, axis=1) < max_range + radius)
        if not len(near):
            continue
        extent = group.azimuth_extent(origin, rot, near) if isinstance(group, Boxes) else None
        r0, nr, c0, nc = _windows(centre_s[near], radius[near], elevation, width, extent)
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
        if speeds is not None:
            found.speed[idx] = speeds[g][prim[first]]
        best = best.merge(found)
    return best
