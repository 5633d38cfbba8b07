"""Reference trajectories (odometry on the target scans) computed once and cached on disk.

The SLAM loss compares the odometry of a model's scans with that of the target scans; the latter does not
depend on the model, so the stage that builds the training windows can compute it once, for every window,
and store it beside its other outputs. A cache file (.npz) holds
  keys         (M,) int64: the caller's window keys (e.g. the first frame of each window)
  poses        (M, T, 4, 4) float32: the windows' reference poses (pose 0 the identity)
  fingerprint  str: what the poses depend on (ICP parameters, data identity); a different fingerprint is a
               cache miss, so changed parameters never reuse stale references.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch

from diffslam.atomic import atomic_path
from diffslam.config.slam import IcpParams, SlamParams
from diffslam.slam.icp import resolve_icp_params


def fingerprint(config: IcpParams | SlamParams | None, *parts: str) -> str:
    """A hex digest of the ICP parameters and any further identifying strings (dataset, layout, strides)."""
    payload = json.dumps([resolve_icp_params(config).model_dump(mode="json"), list(parts)], sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()


def tensor_digest(*tensors: torch.Tensor) -> str:
    """A hex digest of the shapes, dtypes and bytes of tensors (on any device): the identity of the data that
    reference trajectories are computed on."""
    h = hashlib.sha256()
    for t in tensors:
        t = t.detach().contiguous().cpu()
        h.update(f"{tuple(t.shape)}{t.dtype}".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    return h.hexdigest()


def load_references(path: str | Path, expected: str) -> dict[int, torch.Tensor] | None:
    """{key: (T, 4, 4) poses} from a cache file, or None when it is absent or its fingerprint differs."""
    path = Path(path)
    if not path.is_file():
        return None
    with np.load(path) as z:
        if str(z["fingerprint"]) != expected:
            return None
        return {int(k): torch.from_numpy(p) for k, p in zip(z["keys"], z["poses"], strict=True)}


def save_references(path: str | Path, expected: str, references: dict[int, torch.Tensor]) -> Path:
    """Write {key: (T, 4, 4) poses} atomically with its fingerprint."""
    keys = sorted(references)
    poses = torch.stack([references[k].detach().float().cpu() for k in keys]).numpy()
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, keys=np.asarray(keys, dtype=np.int64), poses=poses, fingerprint=np.asarray(expected))
    return Path(path)


def cached_references(path: str | Path | None, expected: str, keys: Sequence[int],
                      compute: Callable[[list[int]], torch.Tensor], chunk: int = 32) -> dict[int, torch.Tensor]:
    """{key: (T, 4, 4) poses} of every window key, read from `path` when it holds them all under the
    `expected` fingerprint, else computed with `compute(keys chunk) -> (len, T, 4, 4)` in chunks of
    `chunk` windows (one batched odometry call each) and written to `path` (None: not cached)."""
    if path is not None:
        cached = load_references(path, expected)
        if cached is not None and all(int(k) in cached for k in keys):
            return cached
    out: dict[int, torch.Tensor] = {}
    keys = [int(k) for k in keys]
    for start in range(0, len(keys), chunk):
        part = keys[start:start + chunk]
        with torch.no_grad():
            poses = compute(part)
        out.update({k: p.detach() for k, p in zip(part, poses, strict=True)})
    if path is not None:
        save_references(path, expected, out)
    return out
