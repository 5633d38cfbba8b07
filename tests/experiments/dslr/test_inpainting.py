"""The masked inpainting translator: its mask target on a synthetic pair, the exact composition, the ray-drop head."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from diffslam.data.projection import SphericalProjection
from diffslam.experiments.range_images.config import CropParams, ModelParams
from diffslam.experiments.range_images.losses import chamfer_per_scan, normalised_xyz
from diffslam.experiments.range_images.preprocess import RangeLayout, fill_row_holes
from diffslam.metrics.chamfer import chamfer_distance
from diffslam.models.inpainting import (
    MaskedInpainter,
    compose,
    drop_invalid,
    dynamic_mask_target,
    fill_from_row_neighbours,
    fill_with_row_chords,
)

SMALL = ModelParams(base_channels=4, stages=2, latent=8)


def synthetic_pair(batch: int = 2) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(dynamic, static, car) on an 8 x 32 grid: a static street at d = 0.5 (z = -0.1), and in the dynamic image
    a car at d = 0.1 (z = 0.0) over rows 4-7, a different column span per frame; `car` (B, 1, 8, 32) marks it."""
    static = torch.stack((torch.full((batch, 8, 32), 0.5), torch.full((batch, 8, 32), -0.1)), dim=1)
    car = torch.zeros(batch, 1, 8, 32)
    for b in range(batch):
        car[b, :, 4:, 3 + 9 * b: 11 + 9 * b] = 1
    dynamic = torch.where(car.bool(), torch.tensor([0.1, 0.0]).view(1, 2, 1, 1), static)
    return dynamic, static, car


def test_mask_target_marks_exactly_where_the_pair_differs():
    dynamic, static, car = synthetic_pair()
    assert torch.equal(dynamic_mask_target(dynamic, static, 0.01), car)
    noisy = static + 0.005  # below the tolerance: static
    assert dynamic_mask_target(noisy, static, 0.01).sum() == 0
    assert torch.equal(dynamic_mask_target(dynamic, dynamic, 0.01), torch.zeros_like(car))


@pytest.mark.slow  # 150 training steps of the inpainter
def test_the_mask_head_learns_the_pair_supervision():
    torch.manual_seed(0)
    dynamic, static, car = synthetic_pair()
    target = dynamic_mask_target(dynamic, static, 0.01)
    net = MaskedInpainter(8, 32, SMALL)
    opt = torch.optim.Adam(net.parameters(), lr=0.01)
    bce = torch.nn.BCEWithLogitsLoss()
    for _ in range(150):
        _, logits, _ = net(dynamic)
        loss = bce(logits, target)
        opt.zero_grad()
        loss.backward()
        opt.step()
    net.eval()
    with torch.no_grad():
        _, logits, _ = net(dynamic)
    predicted = logits > 0
    assert (predicted == car.bool()).float().mean() > 0.97
    out = net.translate(dynamic)
    assert torch.equal(out[~predicted.expand_as(out)], dynamic[~predicted.expand_as(out)])


def test_composed_output_is_the_input_where_the_mask_is_zero_and_the_mask_gets_a_gradient():
    torch.manual_seed(1)
    inputs, decoded = torch.randn(2, 2, 8, 32), torch.randn(2, 2, 8, 32)
    logits = torch.randn(2, 1, 8, 32, requires_grad=True)
    out = compose(inputs, decoded, logits)
    off = (logits <= 0).expand_as(out)
    assert torch.equal(out[off], inputs[off]) and torch.equal(out[~off], decoded[~off])
    ((out - decoded) ** 2).sum().backward()  # pulling toward the decoded image raises the unmasked logits
    assert (logits.grad[logits <= 0] < 0).all() and (logits.grad[logits > 0] == 0).all()
    net = MaskedInpainter(8, 32, SMALL).eval()
    images = torch.rand(3, 2, 8, 32)
    with torch.no_grad():
        _, mask_logits, _ = net(images)
        translated = net.translate(images)
    static = (mask_logits <= 0).expand_as(images)
    assert static.any() and torch.equal(translated[static], images[static])


def test_an_untrained_translator_fills_its_masked_pixels_from_the_row_and_keeps_the_rest():
    torch.manual_seed(2)
    images = torch.rand(2, 2, 8, 32)
    net = MaskedInpainter(8, 32, SMALL, fill="nearest").eval()
    with torch.no_grad():
        decoded, logits, _ = net(images)
        out = net.translate(images)
    holes = logits > 0
    assert holes.any() and (~holes).any()
    expected = torch.from_numpy(fill_row_holes(images.numpy(), (~holes[:, 0]).numpy()))
    assert torch.equal(decoded, expected) and torch.equal(out, expected)


def test_row_fill_matches_the_preprocessing_fill():
    images = torch.rand(3, 2, 8, 32)
    holes = torch.rand(3, 1, 8, 32) < 0.4
    holes[0, :, 2] = True  # a row of holes only: left as it is
    filled = fill_from_row_neighbours(images, holes)
    expected = torch.from_numpy(fill_row_holes(images.numpy(), (~holes[:, 0]).numpy()))
    expected[0, :, 2] = images[0, :, 2]
    assert torch.equal(filled, expected)


def test_chord_fill_brings_back_a_straight_wall_behind_an_actor():
    w = 64
    phi = torch.arange(w) * (2 * torch.pi / w)
    wall = 10.0 / phi.cos()  # the line x = 10 m, seen over azimuths -45..45 degrees
    front = (phi.cos() > 0.71)
    d = torch.where(front, wall, torch.full((w,), 5.0))
    z = 0.1 * d * phi.sin()  # height rising along the wall (linear in y)
    images = torch.stack((d, z)).expand(1, 1, 2, w).reshape(1, 2, 1, w).clone()
    holes = torch.zeros(1, 1, 1, w, dtype=torch.bool)
    holes[..., 2:6] = True  # an actor in front of the wall
    filled = fill_with_row_chords(images, holes)
    assert torch.allclose(filled[0, 0, 0, 2:6], wall[2:6], rtol=1e-5)
    assert torch.allclose(filled[0, 1, 0, 2:6], z[2:6], atol=1e-5)  # z interpolated along the chord
    assert torch.equal(filled[~holes.expand_as(filled)], images[~holes.expand_as(images)])
    nearest = fill_from_row_neighbours(images, holes)
    assert (nearest[0, 0, 0, 3:5] - wall[3:5]).abs().max() > 0.01  # a copy bends the wall into an arc
    edge = torch.zeros_like(holes)
    edge[..., :3] = True  # a run touching the side: the nearest return
    assert torch.equal(fill_with_row_chords(images, edge), fill_from_row_neighbours(images, edge))


def test_the_validity_head_drops_its_no_return_pixels_from_the_point_cloud():
    net = MaskedInpainter(8, 32, SMALL, validity=True).eval()
    torch.nn.init.zeros_(net.validity_head.weight)
    images = torch.rand(2, 2, 8, 32) * 0.5 + 0.2
    with torch.no_grad():
        net.validity_head.bias.fill_(1.0)
        kept = net.translate(images)
        net.validity_head.bias.fill_(-1.0)
        dropped = net.translate(images)
    assert (kept[:, 0] != 0).all() and (dropped == 0).all()
    logits = torch.where(torch.arange(32) < 16, 1.0, -1.0).expand(2, 1, 8, 32)
    half = drop_invalid(images, logits)
    assert torch.equal(half[..., :16], images[..., :16]) and (half[..., 16:] == 0).all()
    # the Chamfer distance counts the kept pixels only: the dropped ones are no points (not points at the origin)
    sensor = SphericalProjection.uniform(8, 4.0, -20.0, 64)
    layout = RangeLayout.from_sensor(sensor, CropParams(row_start=0, row_stop=8, column_step=2), 10.0)
    pred, target = normalised_xyz(half, layout).flatten(1, 2), normalised_xyz(images, layout).flatten(1, 2)
    left = (torch.arange(32) < 16).expand(2, 8, 32).flatten(1)
    expected = chamfer_distance(pred, target, a_mask=left).numpy()
    assert np.allclose(chamfer_per_scan(half, images, layout), expected)
    at_origin = chamfer_distance(pred, target).numpy()
    assert (at_origin > expected).all()
