"""Data association for ICP: which target point each (transformed) source point is paired with.

Two kinds, built once per target scan and queried every iteration:
- `NearestNeighbourIndex`: unorganised clouds, a KD-tree (scipy's cKDTree) over the target's valid points;
- `ProjectiveIndex`: organised range images, the source point is projected into the target's pixel grid
  with a `SphericalProjection` and paired with the target point in that pixel.
Indices carry no gradient; the caller gathers target points and normals with them, which do.
"""

from __future__ import annotations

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
    """Target pixel that a source point projects into, for organised targets flattened to (B, H*W, 3)."""

    def __init__(self, valid: torch.Tensor, projection: SphericalProjection):
        """valid: (B, H*W) bool, the target pixels holding a return."""
        self.valid = valid.detach()
        self.projection = projection

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) into H*W, found (B, N))."""
        with torch.no_grad():
            row, col, rng = self.projection.project(query.detach())
            inside = (row >= 0) & (rng > 0)
            idx = row.clamp_min(0) * self.projection.width + col
            found = inside & torch.gather(self.valid, 1, idx)
        return idx, found
