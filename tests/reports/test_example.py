"""examples/own_model.py (the README's "SLAM loss in your own model"): it runs, and L_slam alone reaches the model."""

import math

import torch
from helpers.scripts import load_script

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.slam import slam_loss


def _example():
    return load_script("examples/own_model.py")


def test_example_trains_with_finite_losses():
    history = _example().train(steps=1)
    assert len(history) == 1 and all(math.isfinite(v) for h in history for v in h.values())


def test_slam_loss_alone_puts_gradient_on_the_model():
    example = _example()
    clean = example.windows(batch=1, length=3, points=400)
    noisy = clean + 0.05 * torch.randn(clean.shape, generator=torch.Generator().manual_seed(1))
    model = example.Denoiser()
    loss = slam_loss(model(noisy), clean, config=SlamParams(icp=IcpParams(iterations=6)))
    loss.backward()
    grads = torch.cat([p.grad.flatten() for p in model.parameters()])
    assert loss.item() > 0 and torch.isfinite(grads).all() and grads.abs().sum() > 0
