"""The range-image models' reconstruction losses and the task term that carries them."""

import pytest
import torch

from diffslam.config.slam import SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.experiments.range_images.config import RangeImageParams, SlamBranchParams
from diffslam.experiments.range_images.data import RangeSequences
from diffslam.experiments.range_images.losses import reconstruction_loss
from diffslam.experiments.range_images.preprocess import RangeLayout
from diffslam.experiments.range_images.task import RangeTask


def test_l1_and_l2_are_the_mean_absolute_and_squared_errors():
    target = torch.zeros(1, 2, 2, 2)
    pred = target.clone()
    pred[0, 0, 0, 0] = 4.0  # one pixel 4 off, seven exact
    assert float(reconstruction_loss(pred, target, "l1")) == pytest.approx(4 / 8)
    assert float(reconstruction_loss(pred, target, "l2")) == pytest.approx(16 / 8)
    assert float(reconstruction_loss(pred, target)) == pytest.approx(4 / 8)  # the papers' L1 unless asked
    with pytest.raises(ValueError, match="unknown kind 'huber'"):
        reconstruction_loss(pred, target, "huber")


def test_l2_weights_a_far_miss_by_its_size_where_l1_does_not():
    """The reason for l2: a pixel 30 x further off gets 30 x the gradient (l1: the same)."""
    target = torch.zeros(4)
    pred = torch.tensor([0.01, 0.3, 0.0, 0.0], requires_grad=True)
    (g1,) = torch.autograd.grad(reconstruction_loss(pred, target, "l1"), pred)
    (g2,) = torch.autograd.grad(reconstruction_loss(pred, target, "l2"), pred)
    assert float(g1[1] / g1[0]) == pytest.approx(1.0)
    assert float(g2[1] / g2[0]) == pytest.approx(30.0)


def _task(reconstruction: str) -> tuple[RangeTask, torch.Tensor]:
    frames = 6
    images = torch.rand(frames, 2, 4, 8, generator=torch.Generator().manual_seed(0))
    layout = RangeLayout(SphericalProjection.uniform(4, 2.0, -10.0, 8), tuple(torch.linspace(3, -3, 8).tolist()), 10.0)
    data = RangeSequences(images, images, [("a", 0, frames)], [torch.eye(4).repeat(frames, 1, 1).numpy()], layout)
    model = torch.nn.Identity()
    targets = images + 0.5
    task = RangeTask(model, model, images, targets, data, 6, SlamBranchParams(window=3, windows_per_batch=1),
                     SlamParams(), None, reconstruction)
    return task, targets


@pytest.mark.parametrize("kind, expected", [("l1", 0.5), ("l2", 0.25)])
def test_the_task_term_is_named_after_its_loss_and_makes_the_model_loss(kind, expected):
    task, _ = _task(kind)
    (batch,) = list(task.batches(False, torch.Generator().manual_seed(0)))
    terms = task.losses(batch, slam=False)
    assert set(terms) == {kind, "model"}
    assert float(terms[kind]) == pytest.approx(expected) and float(terms["model"]) == pytest.approx(expected)


def test_an_unknown_loss_is_refused_by_the_task_and_the_params():
    with pytest.raises(ValueError, match="unknown reconstruction loss 'l3'"):
        _task("l3")
    with pytest.raises(ValueError, match="reconstruction_loss"):
        RangeImageParams.model_validate({"reconstruction_loss": "l3"})
    assert RangeImageParams().reconstruction_loss == "l1"  # the papers'; l2 blurs the motion away
