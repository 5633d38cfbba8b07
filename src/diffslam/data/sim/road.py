"""The road: a smooth planar centreline with turns, parameterised by arc length s (metres).

Curvature is a sum of smooth bumps (one per turn), clipped so that no bend is tighter than
`EgoParams.min_turn_radius_m` (overlapping bumps would otherwise make hairpins a car cannot take); heading is
its integral, position the heading's integral. Lateral offsets are measured to the left of the driving direction.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from diffslam.config.data import EgoParams

STEP_M = 0.5
"""Spacing of the stored centreline samples."""


@dataclass(frozen=True)
class Road:
    """Centreline samples every STEP_M metres from arc length `s0`: positions (S, 2) and headings (S,) radians."""

    s0: float
    xy: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray  # (S,) 1/metres, positive turning left

    @classmethod
    def random(cls, s_min: float, s_max: float, params: EgoParams, rng: np.random.Generator,
               drive_m: float = 0.0) -> Road:
        """A road over arc lengths [s_min, s_max] whose driven part [0, drive_m] has about `turns_per_100m`
        turns of up to `max_turn_deg` (at least one when it is 100 m or longer and turns_per_100m > 0).

        Each turn spreads its heading change over 20-40 m (a Gaussian curvature bump), as at a junction or bend.
        """
        s = np.arange(s_min, s_max + STEP_M, STEP_M)
        n_turns = rng.poisson(params.turns_per_100m * drive_m / 100.0)
        if drive_m >= 100.0 and params.turns_per_100m > 0:
            n_turns = max(n_turns, 1)
        curvature = np.zeros_like(s)
        for _ in range(n_turns):
            centre = rng.uniform(0.0, drive_m)
            width = rng.uniform(20.0, 40.0) / 4.0  # the sigma of a bump that turns over about 4 sigma
            angle = np.deg2rad(rng.uniform(0.3, 1.0) * params.max_turn_deg) * rng.choice([-1.0, 1.0])
            curvature += angle * np.exp(-0.5 * ((s - centre) / width) ** 2) / (width * np.sqrt(2 * np.pi))
        curvature = np.clip(curvature, -1.0 / params.min_turn_radius_m, 1.0 / params.min_turn_radius_m)
        heading = np.cumsum(curvature) * STEP_M + rng.uniform(0, 2 * np.pi)
        heading -= heading[np.searchsorted(s, 0.0)] - rng.uniform(0, 2 * np.pi)
        step = np.stack((np.cos(heading), np.sin(heading)), axis=1) * STEP_M
        xy = np.cumsum(step, axis=0)
        xy -= xy[np.searchsorted(s, 0.0)]
        return cls(float(s[0]), xy, heading, curvature)

    @property
    def s_max(self) -> float:
        return self.s0 + (len(self.heading) - 1) * STEP_M

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """Curvature (1/m) of the centreline at arc lengths `s` (nearest sample)."""
        i = np.clip(np.round((np.asarray(s, dtype=float) - self.s0) / STEP_M), 0, len(self.heading) - 1)
        return self.curvature[i.astype(np.int64)]

    def pose2d(self, s: np.ndarray, lateral: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(xy (..., 2), heading (...)) at arc lengths `s`, offset `lateral` metres to the left."""
        u = np.clip((np.asarray(s, dtype=float) - self.s0) / STEP_M, 0, len(self.heading) - 1.000001)
        i = np.floor(u).astype(np.int64)
        f = (u - i)[..., None]
        xy = self.xy[i] * (1 - f) + self.xy[i + 1] * f
        heading = self.heading[i] * (1 - f[..., 0]) + self.heading[i + 1] * f[..., 0]
        left = np.stack((-np.sin(heading), np.cos(heading)), axis=-1)
        return xy + left * np.asarray(lateral, dtype=float)[..., None], heading

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.xy)

    def distance_to(self, xy: np.ndarray) -> np.ndarray:
        """(N,) distance (metres) from points (N, 2) to the nearest centreline sample (within STEP_M / 2)."""
        return self._tree.query(xy)[0]

    def nearest_sample(self, xy: np.ndarray) -> np.ndarray:
        """(N,) int64 index of the centreline sample nearest to each point (N, 2)."""
        return self._tree.query(xy)[1]
