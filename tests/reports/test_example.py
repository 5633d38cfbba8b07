"""examples/own_model.py (the README's "SLAM loss in your own model"): it runs, and L_slam alone reaches the model."""

import importlib.util
import math
from pathlib import Path

import torch

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.slam import slam_loss

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "own_model.py"


def _example():
    spec = importlib.util.spec_from_file_location("own_model", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
