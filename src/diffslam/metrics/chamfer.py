"""Chamfer distance between batches of point clouds, differentiable, with bounded memory.

Variants (they differ between papers; say which one a table uses):
- `dslr`: DSLR's definition, the sum over the points of both clouds of the squared distance to the nearest
  point of the other cloud (no mean, no square root), per cloud pair;
- `mean`: the mean squared nearest-neighbour distance in each direction, summed over the two directions
  (pytorch3d's default).
`chamfer_split` divides the distance between a region of the clouds (e.g. the pixels of dynamic objects) and
the rest, each point's term counted where the point lies.
Nearest neighbours come from a KD-tree (scipy's cKDTree, no gradient, memory linear in the points); the
distances to the gathered neighbours carry the gradient. So 100,000-point clouds need O(N) memory, where a
dense distance matrix would need N^2.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch
from scipy.spatial import cKDTree

from diffslam.errors import DataError

Variant = Literal["dslr", "mean"]


def _masks(points: torch.Tensor, mask: torch.Tensor | None, lengths: torch.Tensor | None, name: str) -> torch.Tensor:
    if points.ndim != 3 or points.shape[-1] != 3:
        raise DataError(f"{name}: expected (B, N, 3) points, got shape {tuple(points.shape)}")
    if not torch.isfinite(points).all():
        raise DataError(f"{name}: points hold NaN or inf")
    B, N = points.shape[:2]
    valid = torch.ones(B, N, dtype=torch.bool, device=points.device)
    if mask is not None:
        valid = valid & mask.to(torch.bool)
    if lengths is not None:
        valid = valid & (torch.arange(N, device=points.device)[None] < lengths.to(points.device)[:, None])
    if not bool(valid.any(-1).all()):
        raise DataError(f"{name}: a cloud of the batch has no points")
    return valid


def _nearest_sq(query: torch.Tensor, q_valid: torch.Tensor, ref: torch.Tensor, r_valid: torch.Tensor) -> torch.Tensor:
    """(B, N) squared distance from each query point to its nearest valid reference point (0 where invalid)."""
    q_np = query.detach().cpu().numpy()
    r_np = ref.detach().cpu().numpy()
    rv = r_valid.cpu().numpy()
    idx = np.zeros(q_np.shape[:2], dtype=np.int64)
    workers = torch.get_num_threads()
    for b in range(len(q_np)):
        ids = np.flatnonzero(rv[b])
        _, nn = cKDTree(r_np[b][ids]).query(q_np[b], k=1, workers=workers)
        idx[b] = ids[nn]
    idx_t = torch.from_numpy(idx).to(query.device)
    nearest = ref[torch.arange(len(ref), device=ref.device)[:, None], idx_t]
    return ((query - nearest) ** 2).sum(-1) * q_valid


def chamfer_distance(
    a: torch.Tensor,
    b: torch.Tensor,
    variant: Variant = "dslr",
    *,
    a_mask: torch.Tensor | None = None,
    b_mask: torch.Tensor | None = None,
    a_lengths: torch.Tensor | None = None,
    b_lengths: torch.Tensor | None = None,
) -> torch.Tensor:
    """(B,) Chamfer distance between clouds a (B, N, 3) and b (B, M, 3), in squared input units.

    Padding: `*_mask` (B, N) bool marks real points, `*_lengths` (B,) the number of leading real points;
    padded points are neither queried nor matched. Gradient flows to both a and b.
    """
    ab, ba, va, vb = chamfer_terms(a, b, variant, a_mask=a_mask, b_mask=b_mask, a_lengths=a_lengths,
                                   b_lengths=b_lengths)
    return ab.sum(-1) + ba.sum(-1)


def chamfer_terms(
    a: torch.Tensor,
    b: torch.Tensor,
    variant: Variant = "dslr",
    *,
    a_mask: torch.Tensor | None = None,
    b_mask: torch.Tensor | None = None,
    a_lengths: torch.Tensor | None = None,
    b_lengths: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """The per-point terms of `chamfer_distance`: (a->b (B, N), b->a (B, M), a's valid (B, N), b's valid (B, M));
    each term is its point's squared distance to the other cloud (divided by its cloud's size for `mean`), 0
    where the point is padding. Summing a subset of the terms gives the Chamfer distance's share of that region
    (`chamfer_split`)."""
    if variant not in ("dslr", "mean"):
        raise DataError(f"unknown Chamfer variant '{variant}' (dslr, mean)")
    va, vb = _masks(a, a_mask, a_lengths, "a"), _masks(b, b_mask, b_lengths, "b")
    if a.shape[0] != b.shape[0]:
        raise DataError(f"a holds {a.shape[0]} clouds but b holds {b.shape[0]}")
    ab = _nearest_sq(a, va, b, vb)
    ba = _nearest_sq(b, vb, a, va)
    if variant == "mean":
        ab = ab / va.sum(-1, keepdim=True)
        ba = ba / vb.sum(-1, keepdim=True)
    return ab, ba, va, vb


def chamfer_split(a: torch.Tensor, b: torch.Tensor, a_region: torch.Tensor, b_region: torch.Tensor,
                  variant: Variant = "dslr", *, a_mask: torch.Tensor | None = None,
                  b_mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """((B,) terms of the points inside the region, (B,) terms of the others) of `chamfer_distance(a, b)`:
    `a_region` (B, N) and `b_region` (B, M) bool mark each cloud's points that lie in the region (e.g. the
    pixels a dynamic object covers). The two parts add up to the Chamfer distance."""
    ab, ba, _, _ = chamfer_terms(a, b, variant, a_mask=a_mask, b_mask=b_mask)
    ra, rb = a_region.to(torch.bool), b_region.to(torch.bool)
    inside = (ab * ra).sum(-1) + (ba * rb).sum(-1)
    outside = (ab * ~ra).sum(-1) + (ba * ~rb).sum(-1)
    return inside, outside
