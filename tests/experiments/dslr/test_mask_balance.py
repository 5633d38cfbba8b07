"""The mask head's BCE weight follows the training pairs' share of dynamic pixels (`mask_balance`)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch

from diffslam.experiments.dslr.config import DSLRModelParams
from diffslam.experiments.dslr.pipeline import mask_pos_weight


def _pairs(dynamic_share: float) -> SimpleNamespace:
    """(8, 2, 4, 16) static images and dynamic ones that differ by 5 (normalised units) on the first
    `dynamic_share` of each row's pixels."""
    static = torch.full((8, 2, 4, 16), 0.3)
    dynamic = static.clone()
    dynamic[..., : round(16 * dynamic_share)] += 5.0
    return SimpleNamespace(dynamic=dynamic, static=static)


@pytest.mark.parametrize("share", [0.25, 0.5, 0.75])
def test_the_weight_is_the_bias_times_the_static_to_dynamic_ratio(share):
    arch = DSLRModelParams(mask_pos_weight=2.0, mask_balance=True)
    assert mask_pos_weight(arch, _pairs(share), tolerance=0.01) == pytest.approx(2.0 * (1 - share) / share)


def test_without_balance_the_weight_is_the_parameter():
    arch = DSLRModelParams(mask_pos_weight=4.0, mask_balance=False)
    assert mask_pos_weight(arch, _pairs(0.75), tolerance=0.01) == 4.0


def test_pairs_without_dynamic_pixels_give_a_finite_weight():
    weight = mask_pos_weight(DSLRModelParams(mask_balance=True), _pairs(0.0), tolerance=0.01)
    assert torch.isfinite(torch.tensor(weight)) and weight > 0
