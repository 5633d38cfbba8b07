"""The region-split Chamfer distance of Tables 2 and A1: `chamfer_dynamic` + `chamfer_static` = `chamfer`; a pair
without dynamic objects has no dynamic part; the oracles bound what a translator can reach."""

import numpy as np
import pytest
import torch

from diffslam.data.projection import SphericalProjection
from diffslam.experiments.range_images.losses import chamfer_per_scan, chamfer_split_per_scan
from diffslam.experiments.range_images.preprocess import RangeLayout
from diffslam.metrics.references import copy_input, oracle_delete, oracle_fill

LAYOUT = RangeLayout(SphericalProjection.uniform(6, 2.0, -20.0, 32), tuple(np.linspace(np.pi, -np.pi, 32,
                                                                                       endpoint=False)), 40.0)


def _pair(seed: int = 0):
    """(dynamic, static, region): static polar images of a street and a dynamic copy in which a near object
    covers a block of pixels."""
    g = torch.Generator().manual_seed(seed)
    static = torch.stack((0.2 + 0.6 * torch.rand(3, 6, 32, generator=g), -0.04 + 0.02 * torch.rand(3, 6, 32,
                                                                                                  generator=g)), 1)
    region = torch.zeros(3, 6, 32, dtype=torch.bool)
    region[:, 2:5, 10:16] = True
    dynamic = static.clone()
    dynamic[:, 0][region] = 0.08  # an object 3 m away in front of the static scene
    return dynamic, static, region


def test_parts_add_up_to_the_chamfer_distance():
    dynamic, static, region = _pair()
    inside, outside = chamfer_split_per_scan(dynamic, static, LAYOUT, region)
    np.testing.assert_allclose(inside + outside, chamfer_per_scan(dynamic, static, LAYOUT), rtol=1e-6)
    assert (inside > 0).all() and (inside > outside).all()  # the object is where the copy's error lies


def test_a_static_pair_has_no_dynamic_part():
    _, static, region = _pair(1)
    inside, outside = chamfer_split_per_scan(static, static, LAYOUT, torch.zeros_like(region))
    assert (inside == 0).all() and np.allclose(outside, 0)


def test_oracles_lie_below_copying():
    dynamic, static, region = _pair(2)
    copy = chamfer_per_scan(copy_input(dynamic), static, LAYOUT)
    fill = chamfer_per_scan(oracle_fill(dynamic, static, region), static, LAYOUT)
    delete = chamfer_per_scan(oracle_delete(dynamic, region), static, LAYOUT)
    assert (fill < copy).all() and np.allclose(fill, 0)
    assert (delete < copy).all() and (delete > fill).all()
    assert torch.equal(oracle_delete(dynamic, region)[:, :, ~region[0]], dynamic[:, :, ~region[0]])
    assert (oracle_delete(dynamic, region)[:, :, region[0]] == 0).all()


@pytest.mark.parametrize("seed", [3, 4])
def test_the_split_is_per_point(seed):
    dynamic, static, region = _pair(seed)
    everything = torch.ones_like(region)
    inside, outside = chamfer_split_per_scan(dynamic, static, LAYOUT, everything)
    assert np.allclose(outside, 0) and np.allclose(inside, chamfer_per_scan(dynamic, static, LAYOUT))
