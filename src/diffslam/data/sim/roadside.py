"""The road's cross-section: what makes the ground beside a street not a plane in the sensor frame.

Heights are offsets (metres) added to the terrain, as functions of the signed lateral offset d from the
nearest centreline sample (left positive) and of the arc length s there. Per side of the road, with
w = road_half_width, c = w + PARKING_M the curb line and e = c + sidewalk_width the sidewalk's back edge:

- lanes and parking strip, |d| < c: camber, falling from the crown at `camber` (rise over run);
- curb at |d| = c: a step up by the side's curb height (`curb_height_m`), lowered to the road by driveway
  ramps (`driveways_per_100m`, DRIVEWAY_M wide, RAMP_M ramps along s);
- sidewalk, c < |d| < e: that raised level, falling 2% toward the curb;
- beyond, a ditch (depth varying along s up to `ditch_depth_m`, DITCH_WIDTH_M wide, cosine profile) and a
  bank that rises (a cutting) or falls (an embankment) by H(s), |H| <= `bank_height_m`, at `bank_slope`, to
  the surrounding terrain, which stays at that offset.

Every surface here is ground, as SemanticKITTI labels road, parking, sidewalk (with its curb) and terrain.
The bank is rasterised apart and smoothed (BANK_SMOOTH_M): where two stretches of a bending road are both
near a point, its nearest stretch changes and so would the bank height; smoothing keeps the field continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from diffslam.config.data import RoadsideParams, SceneParams
from diffslam.data.sim.road import STEP_M, Road
from diffslam.data.sim.scene import PARKING_M

DRIVEWAY_M = 4.0
RAMP_M = 1.5
DITCH_WIDTH_M = 1.5
SIDEWALK_FALL = 0.02
BANK_SMOOTH_M = 2.0
"""Gaussian sigma of the bank raster."""
CHUNK = 1 << 16


def _waves(s: np.ndarray, wavelengths: np.ndarray, phases: np.ndarray) -> np.ndarray:
    """Mean of sinusoids in s: a smooth signal in [-1, 1] along the road."""
    return np.mean([np.sin(2 * np.pi * s / lam + ph) for lam, ph in zip(wavelengths, phases, strict=True)], axis=0)


@dataclass(frozen=True)
class Roadside:
    """One road's cross-section parameters; index 0 is the right side (d < 0), 1 the left."""

    road: Road
    half_width: float
    sidewalk: float
    camber: float
    curb: np.ndarray  # (2,) metres
    driveways: list  # per side, (K,) arc lengths of driveway centres
    ditch: tuple  # per side, (depth m, wavelengths (2,), phases (2,))
    bank: tuple  # per side, (mean in [-1, 1], wavelengths (2,), phases (2,))
    params: RoadsideParams

    @classmethod
    def random(cls, road: Road, scene: SceneParams, p: RoadsideParams, rng: np.random.Generator) -> Roadside:
        """Draw each side's curb height, driveways (Poisson along the road), ditch depth and the slow waves in
        s that set where ditches run and how high the bank stands."""
        length = road.s_max - road.s0
        curb = rng.uniform(*p.curb_height_m, 2)
        driveways = [rng.uniform(road.s0, road.s_max, rng.poisson(p.driveways_per_100m * length / 100))
                     for _ in range(2)]
        ditch = tuple((p.ditch_depth_m * rng.uniform(0.5, 1.0), rng.uniform(*p.bank_wavelength_m, 2),
                       rng.uniform(0, 2 * np.pi, 2)) for _ in range(2))
        bank = tuple((rng.uniform(-0.5, 0.5), rng.uniform(*p.bank_wavelength_m, 2), rng.uniform(0, 2 * np.pi, 2))
                     for _ in range(2))
        return cls(road, scene.road_half_width, scene.sidewalk_width, p.camber, curb, driveways, ditch, bank, p)

    def frame(self, xy: np.ndarray, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(s (N,), d (N,)): arc length and signed lateral offset (m, left positive) of points (N, 2) from
        their nearest centreline samples (`index` (N,) when known)."""
        i = self.road.nearest_sample(xy) if index is None else index
        left = np.stack((-np.sin(self.road.heading[i]), np.cos(self.road.heading[i])), axis=1)
        d = np.einsum("ij,ij->i", xy - self.road.xy[i], left)
        return self.road.s0 + i * STEP_M, d

    def _nearest_on_grid(self, x: np.ndarray, y: np.ndarray, cell: float, stride: int = 2,
                         reach: int = 4) -> np.ndarray:
        """(nx * ny,) nearest centreline sample of each grid point: exact (a tree query) on every `stride`-th
        point, then the nearest of the `reach` samples either side of that one for the points around it, which lie
        within (stride - 1) * cell * sqrt(2) metres. Several times cheaper than a tree query per grid point."""
        coarse = self.road.nearest_sample(np.stack((x[::stride, ::stride].ravel(), y[::stride, ::stride].ravel()),
                                                   axis=1)).reshape(x[::stride, ::stride].shape)
        nx, ny = x.shape
        base = coarse[np.arange(nx)[:, None] // stride, np.arange(ny)[None, :] // stride].ravel()
        xy = np.stack((x.ravel(), y.ravel()), axis=1)
        out = np.empty(len(base), np.int64)
        last = len(self.road.heading) - 1
        for k in range(0, len(base), CHUNK):
            cand = np.clip(base[k:k + CHUNK, None] + np.arange(-reach, reach + 1)[None], 0, last)
            dist = ((self.road.xy[cand] - xy[k:k + CHUNK, None]) ** 2).sum(-1)
            out[k:k + CHUNK] = cand[np.arange(len(cand)), dist.argmin(1)]
        return out

    def _curb_factor(self, s: np.ndarray, side: int) -> np.ndarray:
        """(N,) in [0, 1]: 1 along a curb, 0 across a driveway, linear on its ramps."""
        factor = np.ones_like(s)
        for centre in self.driveways[side]:
            gap = np.abs(s - centre) - DRIVEWAY_M / 2
            factor = np.minimum(factor, np.clip(gap / RAMP_M, 0, 1))
        return factor

    def near(self, s: np.ndarray, d: np.ndarray) -> np.ndarray:
        """(N,) camber, curb, sidewalk and ditch offsets (m) at arc lengths `s` and lateral offsets `d`."""
        a = np.abs(d)
        side = (d > 0).astype(np.int64)
        curb_line, back = self.half_width + PARKING_M, self.half_width + PARKING_M + self.sidewalk
        h = -self.camber * np.minimum(a, curb_line)
        raise_ = np.zeros_like(s)
        ditch = np.zeros_like(s)
        for k in (0, 1):
            on = side == k
            raise_[on] = self.curb[k] * self._curb_factor(s[on], k)
            depth, lam, ph = self.ditch[k]
            ditch[on] = depth * np.clip(_waves(s[on], lam, ph) * 2, 0, 1)
        walk = np.clip(a - curb_line, 0, self.sidewalk)
        h = h + np.where(a >= curb_line, raise_ + SIDEWALK_FALL * walk, 0.0)
        u = a - back
        inside = (u > 0) & (u < DITCH_WIDTH_M)
        return h - np.where(inside, ditch * 0.5 * (1 - np.cos(2 * np.pi * u / DITCH_WIDTH_M)), 0.0)

    def bank_height(self, s: np.ndarray, d: np.ndarray) -> np.ndarray:
        """(N,) bank offsets (m): smoothstep from 0 behind the ditch to H(s), then H(s)."""
        side = (d > 0).astype(np.int64)
        target = np.zeros_like(s)
        for k in (0, 1):
            on = side == k
            mean, lam, ph = self.bank[k]
            target[on] = self.params.bank_height_m * np.clip(mean + _waves(s[on], lam, ph), -1, 1)
        u = np.abs(d) - (self.half_width + PARKING_M + self.sidewalk + DITCH_WIDTH_M)
        run = np.maximum(np.abs(target) / self.params.bank_slope, 0.5)
        x = np.clip(u / run, 0, 1)
        return target * x * x * (3 - 2 * x)

    def raster(self, x: np.ndarray, y: np.ndarray, cell: float) -> np.ndarray:
        """(nx, ny) offsets on the grid of world coordinates `x`, `y` (nx, ny) with spacing `cell` metres."""
        xy = np.stack((x.ravel(), y.ravel()), axis=1)
        s, d = self.frame(xy, self._nearest_on_grid(x, y, cell))
        bank = ndimage.gaussian_filter(self.bank_height(s, d).reshape(x.shape), BANK_SMOOTH_M / cell, mode="nearest")
        return self.near(s, d).reshape(x.shape) + bank
