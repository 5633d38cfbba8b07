"""Chamfer distance: both variants against a dense computation, padding, gradients, large clouds."""

import pytest
import torch

from diffslam.errors import DataError
from diffslam.metrics.chamfer import chamfer_distance


def _dense(a: torch.Tensor, b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    d = torch.cdist(a, b) ** 2
    return d.min(2).values, d.min(1).values


def test_variants_match_a_dense_computation():
    g = torch.Generator().manual_seed(0)
    a = torch.randn(3, 60, 3, generator=g, dtype=torch.float64)
    b = torch.randn(3, 80, 3, generator=g, dtype=torch.float64)
    ab, ba = _dense(a, b)
    assert torch.allclose(chamfer_distance(a, b, "dslr"), ab.sum(1) + ba.sum(1))
    assert torch.allclose(chamfer_distance(a, b, "mean"), ab.mean(1) + ba.mean(1))
    assert torch.allclose(chamfer_distance(a, a), torch.zeros(3, dtype=torch.float64))


def test_padding_by_lengths_and_masks_is_ignored():
    g = torch.Generator().manual_seed(1)
    a = torch.randn(1, 50, 3, generator=g)
    b = torch.randn(1, 40, 3, generator=g)
    padded_a = torch.cat((a, torch.full((1, 10, 3), 1e3)), dim=1)
    mask_b = torch.cat((torch.ones(1, 40, dtype=torch.bool), torch.zeros(1, 5, dtype=torch.bool)), dim=1)
    padded_b = torch.cat((b, torch.full((1, 5, 3), -1e3)), dim=1)
    expected = chamfer_distance(a, b, "mean")
    got = chamfer_distance(padded_a, padded_b, "mean", a_lengths=torch.tensor([50]), b_mask=mask_b)
    assert torch.allclose(got, expected)


def test_gradient_flows_to_both_clouds():
    a = torch.randn(2, 30, 3, requires_grad=True)
    b = torch.randn(2, 20, 3, requires_grad=True)
    chamfer_distance(a, b).sum().backward()
    assert a.grad.abs().sum() > 0 and b.grad.abs().sum() > 0


def test_hundred_thousand_point_clouds():
    g = torch.Generator().manual_seed(2)
    a = torch.rand(1, 100_000, 3, generator=g)
    value = chamfer_distance(a, a + 1e-3, "mean")
    assert torch.allclose(value, torch.tensor([6e-6]), rtol=1e-2)


def test_bad_input():
    with pytest.raises(DataError, match="variant"):
        chamfer_distance(torch.zeros(1, 3, 3), torch.zeros(1, 3, 3), "sum")
    with pytest.raises(DataError, match="no points"):
        chamfer_distance(torch.zeros(1, 3, 3), torch.zeros(1, 3, 3), a_lengths=torch.tensor([0]))
    with pytest.raises(DataError, match="shape"):
        chamfer_distance(torch.zeros(3, 3), torch.zeros(1, 3, 3))


def test_the_split_adds_up_and_puts_each_term_where_its_point_lies():
    from diffslam.metrics.chamfer import chamfer_split

    g = torch.Generator().manual_seed(3)
    a = torch.randn(2, 40, 3, generator=g, dtype=torch.float64)
    b = torch.randn(2, 30, 3, generator=g, dtype=torch.float64)
    ra = torch.rand(2, 40, generator=g) < 0.3
    rb = torch.rand(2, 30, generator=g) < 0.3
    inside, outside = chamfer_split(a, b, ra, rb)
    assert torch.allclose(inside + outside, chamfer_distance(a, b))
    ab, ba = _dense(a, b)
    assert torch.allclose(inside, (ab * ra).sum(1) + (ba * rb).sum(1))
    none_in, all_out = chamfer_split(a, b, torch.zeros_like(ra), torch.zeros_like(rb))
    assert torch.equal(none_in, torch.zeros(2, dtype=torch.float64)) and torch.allclose(all_out, chamfer_distance(a, b))
