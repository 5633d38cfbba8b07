"""Nearest neighbours in torch, on the tensors' own device: the GPU route of the unorganised-cloud path.

scipy's cKDTree (`association.NearestNeighbourIndex`, `normals.knn_indices`) runs on the CPU only, so on
CUDA every ICP iteration would copy the clouds to the host and back. Here the pairwise squared distances
of a chunk of queries to all targets are formed with `torch.cdist` and reduced with `topk`; the chunk is
sized so that one (B, chunk, M) distance block holds at most `max_block` elements (256 MiB in float32 by
default), whatever the cloud sizes. Exact brute force: O(N M) work, which a GPU does faster than a KD-tree
round trip for LiDAR-sized clouds. Indices carry no gradient, as with the KD-tree.
"""

from __future__ import annotations

import torch

MAX_BLOCK = 1 << 26  # elements of one (B, chunk, M) distance block
RERANK = 8  # extra candidates re-ranked by exact distances (cdist's matmul form loses digits far out)


def chunked_knn(query: torch.Tensor, target: torch.Tensor, valid: torch.Tensor, k: int,
                max_block: int = MAX_BLOCK) -> tuple[torch.Tensor, torch.Tensor]:
    """The k nearest valid targets of every query point.

    query: (B, N, 3), target: (B, M, 3) metres; valid: (B, M) bool (targets that may be returned).
    Returns (squared distances (B, N, k), indices into M (B, N, k) int64), nearest first; where a cloud
    has fewer than k valid targets the missing entries have distance inf (their index is meaningless).
    `torch.cdist` forms |q|^2 + |t|^2 - 2 q.t, which at 50 m loses about 1e-4 m^2; the k + RERANK
    nearest by that form are therefore re-ranked by their exact squared distances.
    """
    B, N, _ = query.shape
    M = target.shape[1]
    k = min(k, M)
    wide = min(k + RERANK, M)
    with torch.no_grad():
        q, t = query.detach(), target.detach()
        dist_out = torch.empty(B, N, k, dtype=q.dtype, device=q.device)
        idx_out = torch.empty(B, N, k, dtype=torch.long, device=q.device)
        invalid = ~valid[:, None, :]
        chunk = max(1, max_block // max(B * M, 1))
        for start in range(0, N, chunk):
            qc = q[:, start:start + chunk]
            d2 = torch.cdist(qc, t).square_()
            d2.masked_fill_(invalid, float("inf"))
            approx, cand = torch.topk(d2, wide, dim=-1, largest=False, sorted=False)
            cand_pts = torch.gather(t, 1, cand.flatten(1)[..., None].expand(-1, -1, 3)).view(*cand.shape, 3)
            exact = (cand_pts - qc[:, :, None]).square().sum(-1)
            exact = torch.where(torch.isfinite(approx), exact, approx)
            best, order = torch.topk(exact, k, dim=-1, largest=False, sorted=True)
            dist_out[:, start:start + chunk] = best
            idx_out[:, start:start + chunk] = torch.gather(cand, -1, order)
    return dist_out, idx_out


class TorchNearestNeighbourIndex:
    """Drop-in for `association.NearestNeighbourIndex` on any device: the nearest valid target point
    within `max_distance` of each query, for (B, N, 3) queries against (B, M, 3) targets."""

    def __init__(self, target: torch.Tensor, valid: torch.Tensor, max_distance: float):
        self.max_distance = max_distance
        self.target = target.detach()
        self.valid = valid.detach()

    def associate(self, query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """query: (B, N, 3) source points in the target frame -> (indices (B, N) int64, found (B, N) bool)."""
        _, idx = chunked_knn(query, self.target, self.valid, 1)
        idx = idx[..., 0]
        with torch.no_grad():
            nearest = torch.gather(self.target, 1, idx[..., None].expand(*idx.shape, 3))
            exact = (query.detach() - nearest).norm(dim=-1)  # cdist's matmul form is not exact
            found = torch.gather(self.valid, 1, idx) & (exact < self.max_distance)
        return torch.where(found, idx, torch.zeros_like(idx)), found


def knn_indices_torch(points: torch.Tensor, valid: torch.Tensor, k: int) -> torch.Tensor:
    """(B, N, k) indices of each point's k nearest valid points of its own cloud (itself included when
    valid), -1 where fewer exist: the batched torch twin of `normals.knn_indices`.

    points: (B, N, 3) metres; valid: (B, N) bool.
    """
    dist, idx = chunked_knn(points, points, valid, k)
    idx = torch.where(torch.isfinite(dist), idx, torch.full_like(idx, -1))
    if idx.shape[-1] < k:
        pad = torch.full((*idx.shape[:-1], k - idx.shape[-1]), -1, dtype=idx.dtype, device=idx.device)
        idx = torch.cat((idx, pad), dim=-1)
    return idx
