"""The range-image augmentation: exact column permutations, reproducible draws, baseline batches only."""

from __future__ import annotations

import torch

from diffslam.config.slam import SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.experiments.range_images.augment import apply_transforms, column_index, draw_transforms
from diffslam.experiments.range_images.config import AugmentParams, SlamBranchParams
from diffslam.experiments.range_images.data import RangeSequences
from diffslam.experiments.range_images.preprocess import RangeLayout
from diffslam.experiments.range_images.task import RangeTask


def test_mirror_and_shift_permute_the_columns_exactly():
    images = torch.arange(2 * 2 * 3 * 6, dtype=torch.float32).reshape(2, 2, 3, 6)
    out = apply_transforms(images, torch.tensor([False, True]), torch.tensor([2, 0]))
    assert torch.equal(out[0], images[0].roll(2, -1))            # shift: column j comes from j - 2
    assert torch.equal(out[1], images[1].flip(-1))               # mirror: column j comes from w - 1 - j
    both = apply_transforms(images, torch.tensor([True, True]), torch.tensor([1, -1]))
    assert torch.equal(both[0], images[0].roll(1, -1).flip(-1))  # shift, then mirror
    for row in column_index(torch.tensor([True, False]), torch.tensor([3, -2]), 6):
        assert sorted(row.tolist()) == list(range(6))            # a permutation: nothing lost or repeated


def test_the_transform_passes_the_gradient_back_to_the_permuted_pixels():
    images = torch.randn(1, 2, 3, 8, requires_grad=True)
    weights = torch.randn(1, 2, 3, 8)
    (apply_transforms(images, torch.tensor([True]), torch.tensor([3])) * weights).sum().backward()
    expected = weights.flip(-1).roll(-3, -1)                     # the transposed permutation
    assert torch.allclose(images.grad, expected)


def test_draws_are_reproducible_bounded_and_switch_off():
    params = AugmentParams(mirror=True, max_shift_columns=4)
    a = draw_transforms(500, params, torch.Generator().manual_seed(3))
    b = draw_transforms(500, params, torch.Generator().manual_seed(3))
    assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])
    assert a[1].abs().max() == 4 and 0.4 < a[0].float().mean() < 0.6
    mirror, shift = draw_transforms(50, AugmentParams(mirror=False, max_shift_columns=0), torch.Generator())
    assert not mirror.any() and not shift.any()


def _task(augment: AugmentParams | None) -> RangeTask:
    frames = 6
    images = torch.rand(frames, 2, 4, 8)
    layout = RangeLayout(SphericalProjection.uniform(4, 2.0, -10.0, 8), tuple(torch.linspace(3, -3, 8).tolist()), 10.0)
    data = RangeSequences(images, images, [("a", 0, frames)], [torch.eye(4).repeat(frames, 1, 1).numpy()], layout)
    model = torch.nn.Identity()
    return RangeTask(model, model, images, images, data, 2, SlamBranchParams(window=3, windows_per_batch=1),
                     SlamParams(), augment)


def test_only_baseline_batches_are_augmented():
    task = _task(AugmentParams(mirror=True, max_shift_columns=2))
    baseline = list(task.batches(False, torch.Generator().manual_seed(0)))
    assert all("mirror" in b and len(b["mirror"]) == len(b["frames"]) for b in baseline)
    assert any(b["mirror"].any() or b["shift"].any() for b in baseline)  # some transform is not the identity
    assert all("mirror" not in b for b in task.batches(True, torch.Generator().manual_seed(0)))
    # an identity model reconstructs a transformed pair exactly: inputs and targets got the same transform
    assert all(float(task.losses(b, slam=False)["l1"]) == 0.0 for b in baseline)


def test_no_augmentation_keeps_the_batches_as_they_were():
    off = _task(AugmentParams(mirror=False, max_shift_columns=0))
    none = _task(None)
    a = list(off.batches(False, torch.Generator().manual_seed(1)))
    b = list(none.batches(False, torch.Generator().manual_seed(1)))
    assert [x.keys() for x in a] == [{"frames": 0}.keys()] * len(a)
    assert all(torch.equal(x["frames"], y["frames"]) for x, y in zip(a, b, strict=True))
