"""A smooth terrain height field: a sum of long sinusoidal swells (hills) and short ones (bumps).

Analytic, so heights and gradients are exact everywhere, and the ray caster can use the field's Lipschitz
bound (the largest possible slope) to march safely.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from diffslam.config.data import TerrainParams


@dataclass(frozen=True)
class Terrain:
    """h(x, y) = sum_k a_k sin(kx_k x + ky_k y + phase_k), metres, over world x, y in metres."""

    amplitude: np.ndarray  # (K,) metres
    wavevector: np.ndarray  # (K, 2) radians per metre
    phase: np.ndarray  # (K,) radians

    @classmethod
    def random(cls, params: TerrainParams, rng: np.random.Generator) -> Terrain:
        """Hills whose slopes sum to at most `params.max_slope`, plus bumps of `params.bump_amplitude_m`."""
        amps, vecs = [], []
        if params.hills:
            lam = rng.uniform(*params.hill_wavelength_m, params.hills)
            share = rng.dirichlet(np.ones(params.hills))
            # slope of a * sin(2 pi x / lam) peaks at 2 pi a / lam
            amps.append(share * params.max_slope * lam / (2 * np.pi))
            vecs.append(cls._directions(rng, params.hills) * (2 * np.pi / lam)[:, None])
        if params.bumps:
            lam = rng.uniform(*params.bump_wavelength_m, params.bumps)
            amps.append(np.full(params.bumps, params.bump_amplitude_m) * rng.uniform(0.5, 1.0, params.bumps))
            vecs.append(cls._directions(rng, params.bumps) * (2 * np.pi / lam)[:, None])
        amplitude = np.concatenate(amps) if amps else np.zeros(0)
        wavevector = np.concatenate(vecs) if vecs else np.zeros((0, 2))
        return cls(amplitude, wavevector, rng.uniform(0, 2 * np.pi, len(amplitude)))

    @staticmethod
    def _directions(rng: np.random.Generator, n: int) -> np.ndarray:
        ang = rng.uniform(0, 2 * np.pi, n)
        return np.stack((np.cos(ang), np.sin(ang)), axis=1)

    @property
    def max_slope(self) -> float:
        """Upper bound of |grad h| anywhere (the Lipschitz constant of h)."""
        return float(np.sum(np.abs(self.amplitude) * np.linalg.norm(self.wavevector, axis=1)))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Terrain height (metres) at world coordinates `x`, `y` (any equal shapes)."""
        h = np.zeros(np.broadcast(x, y).shape)
        for a, (kx, ky), p in zip(self.amplitude, self.wavevector, self.phase, strict=True):
            h += a * np.sin(kx * x + ky * y + p)
        return h

    def gradient(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dh/dx, dh/dy) at `x`, `y`."""
        gx = np.zeros(np.broadcast(x, y).shape)
        gy = np.zeros_like(gx)
        for a, (kx, ky), p in zip(self.amplitude, self.wavevector, self.phase, strict=True):
            c = a * np.cos(kx * x + ky * y + p)
            gx += kx * c
            gy += ky * c
        return gx, gy


def slope_bound(heights: np.ndarray, cell: float) -> float:
    """Upper bound of |grad h| of the bilinear interpolant of `heights` (nx, ny) sampled every `cell` metres:
    its x (y) derivative is a blend of the cell's x (y) differences."""
    gx = np.abs(np.diff(heights, axis=0)).max(initial=0.0) / cell
    gy = np.abs(np.diff(heights, axis=1)).max(initial=0.0) / cell
    return float(np.hypot(gx, gy))


@dataclass(frozen=True)
class HeightField:
    """A terrain sampled on a regular grid (`cell` metres from `origin` (2,)), read by bilinear interpolation.

    The ray caster reads heights many times per sweep; a lookup is several times cheaper than summing the
    sinusoids. `max_slope` bounds the interpolant's slope everywhere (its largest cell differences), which the
    ray caster's marching relies on.
    """

    heights: np.ndarray  # (nx, ny) metres
    origin: np.ndarray  # (2,) world x, y of sample [0, 0]
    cell: float
    max_slope: float

    @classmethod
    def sample(cls, terrain: Terrain, lo: np.ndarray, hi: np.ndarray, cell: float = 0.5,
               offset=None) -> HeightField:
        """Sample `terrain` over the world box [lo, hi] (2,) metres, plus `offset.raster(x, y, cell)` (nx, ny)
        metres where given (the road's cross-section, `diffslam.data.sim.roadside.Roadside`)."""
        xs = np.arange(lo[0], hi[0] + cell, cell)
        ys = np.arange(lo[1], hi[1] + cell, cell)
        x, y = np.meshgrid(xs, ys, indexing="ij")
        heights = terrain.height(x, y)
        if offset is not None:
            heights = heights + offset.raster(x, y, cell)
        return cls(heights, np.array([xs[0], ys[0]]), cell, slope_bound(heights, cell))

    def _cells(self, x: np.ndarray, y: np.ndarray):
        nx, ny = self.heights.shape
        u = np.clip((x - self.origin[0]) / self.cell, 0, nx - 1.000001)
        v = np.clip((y - self.origin[1]) / self.cell, 0, ny - 1.000001)
        i, j = u.astype(np.int64), v.astype(np.int64)
        flat = self.heights.ravel()
        k = i * ny + j
        return u - i, v - j, flat[k], flat[k + ny], flat[k + 1], flat[k + ny + 1]

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Height (metres) at world `x`, `y` (equal shapes); clamped to the sampled box outside it."""
        fu, fv, h00, h10, h01, h11 = self._cells(np.asarray(x, float), np.asarray(y, float))
        return (h00 * (1 - fu) + h10 * fu) * (1 - fv) + (h01 * (1 - fu) + h11 * fu) * fv

    def gradient(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dh/dx, dh/dy) of the interpolant at `x`, `y`."""
        fu, fv, h00, h10, h01, h11 = self._cells(np.asarray(x, float), np.asarray(y, float))
        gx = ((h10 - h00) * (1 - fv) + (h11 - h01) * fv) / self.cell
        gy = ((h01 - h00) * (1 - fu) + (h11 - h10) * fu) / self.cell
        return gx, gy
