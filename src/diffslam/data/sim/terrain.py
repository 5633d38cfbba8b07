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
