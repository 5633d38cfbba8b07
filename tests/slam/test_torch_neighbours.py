"""The GPU route of nearest neighbours (chunked torch distances) agrees with the KD-tree route."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from diffslam.config.slam import IcpParams
from diffslam.slam import icp
from diffslam.slam.association import NearestNeighbourIndex
from diffslam.slam.normals import knn_indices, pca_normals
from diffslam.slam.torch_neighbours import TorchNearestNeighbourIndex, chunked_knn, knn_indices_torch


def _clouds(seed: int = 0, b: int = 2, n: int = 300) -> tuple[torch.Tensor, torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    points = torch.rand(b, n, 3, generator=gen, dtype=torch.float64) * torch.tensor([20.0, 20.0, 3.0],
                                                                                   dtype=torch.float64)
    valid = torch.rand(b, n, generator=gen) > 0.3
    return points, valid


def test_chunked_knn_is_exact_whatever_the_chunk():
    points, valid = _clouds()
    query = points + 0.05
    whole_d, whole_i = chunked_knn(query, points, valid, 4)
    tiny_d, tiny_i = chunked_knn(query, points, valid, 4, max_block=700)  # one query row per block
    assert torch.equal(whole_i, tiny_i)
    torch.testing.assert_close(whole_d, tiny_d)
    brute = torch.cdist(query, points, compute_mode="donot_use_mm_for_euclid_dist").square()
    brute[~valid[:, None, :].expand_as(brute)] = float("inf")
    torch.testing.assert_close(whole_d, brute.sort(-1).values[..., :4])
    assert valid.gather(1, whole_i.flatten(1)).all()


def test_far_float32_points_get_their_exact_nearest_neighbour():
    """At 60-70 m, cdist's matmul form errs by ~1e-4 m^2, more than the gaps between close candidates."""
    gen = torch.Generator().manual_seed(6)
    target = (torch.rand(1, 4000, 3, generator=gen) * torch.tensor([4.0, 4.0, 1.0]) + 60.0)
    query = target[:, :1500] + 0.01 * torch.randn(1, 1500, 3, generator=gen)
    valid = torch.ones(1, 4000, dtype=torch.bool)
    exact = torch.cdist(query.double(), target.double(), compute_mode="donot_use_mm_for_euclid_dist")
    _, idx = chunked_knn(query, target, valid, 1)
    assert torch.equal(idx[..., 0], exact.argmin(-1))


def test_torch_index_associates_as_the_kd_tree():
    points, valid = _clouds(1)
    gen = torch.Generator().manual_seed(2)
    query = points[:, :200] + 0.4 * torch.randn(2, 200, 3, generator=gen, dtype=torch.float64)
    want_idx, want_found = NearestNeighbourIndex(points, valid, 0.5).associate(query)
    got_idx, got_found = TorchNearestNeighbourIndex(points, valid, 0.5).associate(query)
    assert 0 < int(want_found.sum()) < want_found.numel()  # some pairs gated out by the distance
    assert torch.equal(got_found, want_found)
    assert torch.equal(got_idx[got_found], want_idx[want_found])


def test_torch_knn_matches_the_kd_tree_knn_with_few_valid_points():
    points, valid = _clouds(3, b=1, n=120)
    valid[0, 5:] = False  # 5 valid points, k = 8: three slots of every row empty
    want = knn_indices(points[0].numpy(), valid[0].numpy(), 8)
    got = knn_indices_torch(points, valid, 8)[0].numpy()
    assert (got[:, 5:] == -1).all() and (want[:, 5:] == -1).all()
    assert all(set(g) == set(w) for g, w in zip(got[:, :5], want[:, :5], strict=True))
    points, valid = _clouds(4)
    want = np.stack([knn_indices(points[b].numpy(), valid[b].numpy(), 6) for b in range(2)])
    assert np.array_equal(knn_indices_torch(points, valid, 6).numpy(), want)  # no ties in random clouds


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_icp_and_normals_agree_with_cpu():
    points, valid = _clouds(5, n=2000)
    cpu_n, cpu_ok = pca_normals(points, valid, 10)
    gpu_n, gpu_ok = pca_normals(points.cuda(), valid.cuda(), 10)
    assert torch.equal(gpu_ok.cpu(), cpu_ok)
    torch.testing.assert_close((gpu_n.cpu() * cpu_n).sum(-1).abs()[cpu_ok],
                               torch.ones(int(cpu_ok.sum()), dtype=points.dtype), atol=1e-6, rtol=0)
    angle = torch.tensor(0.05, dtype=torch.float64)
    rot = torch.tensor([[angle.cos(), -angle.sin(), 0], [angle.sin(), angle.cos(), 0], [0, 0, 1]],
                       dtype=torch.float64)
    source = points @ rot.T + torch.tensor([0.2, -0.1, 0.0], dtype=torch.float64)
    params = IcpParams(iterations=15, max_distance=2.0)
    on_cpu = icp(source.float(), points.float(), config=params).transform
    on_gpu = icp(source.float().cuda(), points.float().cuda(), config=params).transform
    assert on_gpu.is_cuda
    torch.testing.assert_close(on_gpu.cpu(), on_cpu, atol=1e-3, rtol=0)
