"""Data association for ICP: which target point each (transformed) source point is paired with.

Kinds, built once per target scan and queried every iteration:
- `NearestNeighbourIndex`: unorganised clouds, a KD-tree (scipy's cKDTree) over the target's valid points;
- `ProjectiveIndex`: organised range images, the source point is projected into the target's pixel grid
  with a `SphericalProjection` and paired with the target point in that pixel;
- `WindowIndex`: organised range images, the source point is projected likewise and paired with the nearest
  valid target point in the k x k pixel window around that pixel (azimuth wraps, beams do not): as cheap as
  projection and fully vectorised in torch, but robust to the pixel shifts of noisy or moving scans.
Indices carry no gradient; the caller gathers target points and normals with them, which do.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from scipy.spatial import cKDTree

from diffslam.data.projection import SphericalProjection


class NearestNeighbourIndex:
    """Nearest valid target point within `max_distance`, for (B, N, 3) queries against (B, M, 3) targets."""

    def __init__(self, target: torch.Tensor, valid: torch.Tensor, max_distance: float):
        self.max_distance = max_distance
        self.device = target.device
        tgt = target.detach().cpu().numpy()
        val = valid.detach().cpu().numpy()
        self._ids = [np.flatnonzero(val[b]) for b in range(len(tgt))]
        self._trees = [cKDTree(tgt[b][ids]) if len(ids) else None for b, ids in enumerate(self._ids)]

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) int64, found (B, N) bool)."""
        q = query.detach().cpu().numpy()
        idx = np.zeros(q.shape[:2], dtype=np.int64)
        found = np.zeros(q.shape[:2], dtype=bool)
        workers = torch.get_num_threads()
        for b, tree in enumerate(self._trees):
            if tree is None:
                continue
            _, nn = tree.query(q[b], k=1, distance_upper_bound=self.max_distance, workers=workers)
            hit = nn < len(self._ids[b])
            idx[b, hit] = self._ids[b][nn[hit]]
            found[b] = hit
        return torch.from_numpy(idx).to(self.device), torch.from_numpy(found).to(self.device)


class ProjectiveIndex:
    """Target pixel that a source point projects into, for organised targets flattened to (B, H*W, 3).

    Same pixel rule as `SphericalProjection.project` (nearest beam, azimuth column, outside beyond one beam
    spacing), but the nearest beam is found by a binary search over the midpoints between beams, O(N log H)
    instead of an (N, H) arg-min, since this runs every ICP iteration.
    """

    def __init__(self, valid: torch.Tensor, projection: SphericalProjection):
        """valid: (B, H*W) bool, the target pixels holding a return."""
        self.valid = valid.detach()
        self.width = projection.width
        el = torch.deg2rad(torch.tensor(projection.elevation_deg, dtype=torch.float64))
        order = torch.argsort(el)
        sorted_el = el[order]
        spacing = float((sorted_el[1:] - sorted_el[:-1]).max()) if len(el) > 1 else 0.1
        dev = valid.device
        self._rows = order.to(dev)
        self._mid = ((sorted_el[1:] + sorted_el[:-1]) / 2).to(dev)
        self._lo = float(sorted_el[0]) - spacing
        self._hi = float(sorted_el[-1]) + spacing

    def pixels(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) points in the target frame -> (row (B, N), column (B, N) int64, inside (B, N))."""
        with torch.no_grad():
            q = query.detach()
            planar = torch.hypot(q[..., 0], q[..., 1])
            el = torch.atan2(q[..., 2], planar)
            az = torch.atan2(q[..., 1], q[..., 0])
            col = torch.floor((1.0 - az / math.pi) * 0.5 * self.width).long().clamp_(0, self.width - 1)
            row = self._rows[torch.searchsorted(self._mid.to(el.dtype), el.contiguous())]
            inside = (el >= self._lo) & (el <= self._hi) & ((planar > 0) | (q[..., 2] != 0))
        return row, col, inside

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) into H*W, found (B, N))."""
        row, col, inside = self.pixels(query)
        idx = row * self.width + col
        return idx, inside & torch.gather(self.valid, 1, idx)


class WindowIndex:
    """Nearest valid target point within `max_distance` among the k x k target pixels centred on the pixel a
    source point projects into, for organised targets flattened to (B, H*W, 3).

    Rows beyond the image are empty, columns wrap around in azimuth. Candidates are gathered as one
    (B, N, k*k) block per query, so the search costs k*k gathers per point and no Python loop; k = 1 is
    `ProjectiveIndex` plus the distance gate. Indices carry no gradient.
    """

    def __init__(self, target: torch.Tensor, valid: torch.Tensor, projection: SphericalProjection,
                 window: int, max_distance: float):
        """target: (B, H*W, 3) metres; valid: (B, H*W) bool; window: odd k >= 1."""
        self.pixel = ProjectiveIndex(valid, projection)
        self.target = target.detach()
        self.valid = valid.detach()
        self.max_distance = max_distance
        r = window // 2
        dev = target.device
        d = torch.arange(-r, r + 1, device=dev)
        self._drow = d.repeat_interleave(len(d))  # (k*k,) row offsets
        self._dcol = d.repeat(len(d))  # (k*k,) column offsets
        self.height = valid.shape[1] // projection.width

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) into H*W, found (B, N))."""
        row, col, inside = self.pixel.pixels(query)
        width = self.pixel.width
        with torch.no_grad():
            rows = row[..., None] + self._drow  # (B, N, k*k)
            cols = (col[..., None] + self._dcol) % width
            on_image = (rows >= 0) & (rows < self.height) & inside[..., None]
            cand = rows.clamp(0, self.height - 1) * width + cols
            B, N, K = cand.shape
            flat = cand.reshape(B, N * K)
            pts = torch.gather(self.target, 1, flat[..., None].expand(B, N * K, 3)).reshape(B, N, K, 3)
            d2 = (pts - query.detach()[:, :, None]).square_().sum(-1)
            ok = on_image & torch.gather(self.valid, 1, flat).reshape(B, N, K)
            d2.masked_fill_(~ok, float("inf"))
            best, arg = d2.min(-1)
            idx = torch.gather(cand, -1, arg[..., None])[..., 0]
            found = best < self.max_distance**2
        return torch.where(found, idx, torch.zeros_like(idx)), found


def organise(points: torch.Tensor, projection: SphericalProjection) -> torch.Tensor:
    """(N, 3) unorganised points -> (H, W, 3) range-image points, the nearest return kept per pixel and
    zeros where no point falls (for running the projective path on clouds, e.g. in tests and benchmarks)."""
    row, col, rng = projection.project(points)
    keep = row >= 0
    flat = (row * projection.width + col)[keep]
    pts, rng = points[keep], rng[keep].detach()
    order = torch.argsort(rng, descending=True)  # the last write to a pixel wins: the nearest point
    out = torch.zeros(projection.height * projection.width, 3, dtype=points.dtype, device=points.device)
    out[flat[order]] = pts[order]
    return out.reshape(projection.height, projection.width, 3)
