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

    def grid(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The pixel rule as arrays for the compiled kernel: (beams in elevation order (H,) int64, elevations
        between consecutive beams (H - 1,) float64 rad, the lowest and highest elevation inside (rad))."""
        return self._rows.cpu().numpy(), self._mid.to(torch.float64).cpu().numpy(), self._lo, self._hi

    def pixels(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) points in the target frame -> (row (B, N), column (B, N) int64, inside (B, N))."""
        with torch.no_grad():
            # contiguous coordinate planes: atan2 and hypot on the strided x / y / z views are ~5x slower
            x, y, z = query.detach().movedim(-1, 0).contiguous().unbind(0)
            planar = torch.hypot(x, y)
            el = torch.atan2(z, planar)
            az = torch.atan2(y, x)
            col = torch.floor((1.0 - az / math.pi) * 0.5 * self.width).long().clamp_(0, self.width - 1)
            row = self._rows[torch.searchsorted(self._mid.to(el.dtype), el)]
            inside = (el >= self._lo) & (el <= self._hi) & ((planar > 0) | (z != 0))
        return row, col, inside

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) into H*W, found (B, N))."""
        row, col, inside = self.pixels(query)
        idx = row * self.width + col
        return idx, inside & torch.gather(self.valid, 1, idx)


class WindowIndex:
    """Nearest valid target point within `max_distance` among the k x k target pixels centred on the pixel a
    source point projects into, for organised targets flattened to (B, H*W, 3).

    Rows beyond the image are empty, columns wrap around in azimuth. The target is stored once per call as
    a padded image (r = k // 2 wrapped columns each side, r empty rows above and below, empty pixels moved
    far away), as three coordinate planes, so that each query costs k*k flat gathers and no masking, and
    no Python loop; k = 1 is `ProjectiveIndex` plus the distance gate. Indices carry no gradient.
    """

    FAR = 1e6  # metres: where empty pixels of the padded target are put (never within max_distance)

    def __init__(self, target: torch.Tensor, valid: torch.Tensor, projection: SphericalProjection,
                 window: int, max_distance: float):
        """target: (B, H*W, 3) metres; valid: (B, H*W) bool; window: odd k >= 1."""
        self.pixel = ProjectiveIndex(valid, projection)
        self.max_distance = max_distance
        self.radius = r = window // 2
        B = target.shape[0]
        H, W = valid.shape[1] // projection.width, projection.width
        dev = target.device
        with torch.no_grad():
            pts = torch.where(valid[..., None], target.detach(), torch.full_like(target, self.FAR))
            ids = torch.arange(H * W, device=dev).reshape(H, W)
            cols = torch.arange(-r, W + r, device=dev) % W
            image = pts.reshape(B, H, W, 3)[:, :, cols]  # (B, H, W + 2r, 3), columns wrapped
            ids = ids[:, cols]
            far = torch.full_like(image[:, :r], self.FAR)
            image = torch.cat((far, image, far), 1)
            ids = torch.cat((torch.zeros_like(ids[:r]), ids, torch.zeros_like(ids[:r])), 0)
        self.padded_width = W + 2 * r
        self.size = (H + 2 * r) * self.padded_width
        self.planes = image.reshape(-1, 3).T.contiguous()  # (3, B * size)
        self.ids = ids.reshape(-1)  # padded pixel -> pixel of the H*W image
        d = torch.arange(window, device=dev)
        self.offsets = (d[:, None] * self.padded_width + d[None, :]).reshape(-1)  # (k*k,)

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) into H*W, found (B, N))."""
        row, col, inside = self.pixel.pixels(query)
        with torch.no_grad():
            B, N = row.shape
            base = (row * self.padded_width + col + torch.arange(B, device=row.device)[:, None] * self.size
                    ).reshape(-1)  # (B * N,) the window's first padded pixel
            # candidates offset-major, (K, B * N): each gather and the minimum over the K candidates run
            # along contiguous rows (about 1.3 x faster on CPU than (B * N, K) and a minimum over its last axis)
            cand = (self.offsets[:, None] + base).reshape(-1)
            q = query.detach().movedim(-1, 0).reshape(3, 1, -1)  # a view of the ICP's (3, B, N) coordinate planes
            diff = self.planes.index_select(1, cand).view(3, len(self.offsets), -1) - q
            best, arg = (diff * diff).sum(0).min(0)
            best = best.view(B, N)
            idx = self.ids[(base + self.offsets[arg]).view(B, N) % self.size]
            found = inside & (best < self.max_distance**2)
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
