"""Reference trajectories cached on disk: computed once, reused under the same fingerprint, recomputed
when the ICP parameters change."""

import torch

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.slam.reference import cached_references, fingerprint, load_references


def test_references_are_computed_once_and_reused(tmp_path):
    path = tmp_path / "refs.npz"
    calls = []

    def compute(keys):
        calls.append(list(keys))
        return torch.stack([torch.eye(4).expand(3, 4, 4) * (1 + k) for k in keys])

    fp = fingerprint(SlamParams(), "carla64", "40x256")
    first = cached_references(path, fp, [0, 3, 6], compute, chunk=2)
    assert calls == [[0, 3], [6]]
    again = cached_references(path, fp, [0, 3, 6], compute)
    assert len(calls) == 2
    assert all(torch.equal(first[k], again[k]) for k in (0, 3, 6))
    other = fingerprint(IcpParams(iterations=20), "carla64", "40x256")
    assert other != fp and load_references(path, other) is None
    cached_references(path, other, [0, 3, 6], compute)
    assert len(calls) == 3
    cached_references(path, other, [0, 3, 6, 9], compute)  # a key missing from the cache: recomputed
    assert len(calls) == 4
