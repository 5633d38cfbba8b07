"""Using the differentiable SLAM loss in your own model: a short example that runs on a CPU in seconds.

A tiny point-wise network denoises LiDAR scans (it predicts a correction for every point). It is trained
with its own loss, the squared error to the clean scan, plus the SLAM loss of the paper (eq. 1):
L = L_model + gamma * L_slam, where L_slam compares the trajectory that odometry recovers from the
network's scans with the one from the clean scans. Windows of contiguous scans are the batch unit:
(B windows, T scans, N points, xyz metres in each scan's sensor frame).

Run: python examples/own_model.py
"""

from __future__ import annotations

import math

import torch
from torch import nn

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.slam import slam_loss


def room(points: int, gen: torch.Generator) -> torch.Tensor:
    """(points, 3) samples of a 30 m x 12 m room: floor, two side walls, two end walls, a pillar."""
    u = torch.rand(points, 2, generator=gen)
    part = torch.randint(0, 6, (points,), generator=gen)
    x, y = u[:, 0] * 30 - 5, u[:, 1] * 12 - 6
    h = u[:, 1] * 4 - 1.7
    faces = [torch.stack((x, y, torch.full_like(x, -1.7)), 1), torch.stack((x, torch.full_like(x, -6), h), 1),
             torch.stack((x, torch.full_like(x, 6), h), 1), torch.stack((torch.full_like(x, -5), y, h), 1),
             torch.stack((torch.full_like(x, 25), y, h), 1),
             torch.stack((8 + 0.5 * torch.cos(6.3 * u[:, 0]), 2 + 0.5 * torch.sin(6.3 * u[:, 0]), h), 1)]
    return torch.stack(faces, 0)[part, torch.arange(points)]


def windows(batch: int, length: int, points: int, seed: int = 0) -> torch.Tensor:
    """(batch, length, points, 3) clean scans of the room from a sensor driving forward while turning."""
    gen = torch.Generator().manual_seed(seed)
    out = torch.empty(batch, length, points, 3)
    for b in range(batch):
        world = room(points, gen)
        for t in range(length):
            yaw = 0.03 * t + 0.1 * b
            c, s = math.cos(yaw), math.sin(yaw)
            rot = torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            out[b, t] = (world - torch.tensor([0.6 * t, 0.2 * b, 0.0])) @ rot  # world -> sensor frame
    return out


class Denoiser(nn.Module):
    """Point-wise MLP: (..., 3) noisy points -> (..., 3) corrected points."""

    def __init__(self, hidden: int = 32):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(3, hidden), nn.ReLU(), nn.Linear(hidden, 3))

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return points + 0.1 * self.net(points / 10.0)


def train(steps: int = 5, gamma: float = 1.0, seed: int = 0) -> list[dict[str, float]]:
    """Train the denoiser for `steps` steps with L_model + gamma * L_slam; returns the loss terms per step."""
    torch.manual_seed(seed)
    clean = windows(batch=2, length=3, points=800, seed=seed)
    noisy = clean + 0.05 * torch.randn(clean.shape, generator=torch.Generator().manual_seed(seed + 1))
    config = SlamParams(icp=IcpParams(iterations=8, max_distance=1.0))
    model = Denoiser()
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-2)
    history = []
    for _ in range(steps):
        pred = model(noisy)
        loss_model = ((pred - clean) ** 2).sum(-1).mean()
        loss_slam = slam_loss(pred, clean, config=config)  # gradient flows through ICP into the model
        loss = loss_model + gamma * loss_slam
        optimiser.zero_grad()
        loss.backward()
        grad = math.sqrt(sum(float((p.grad**2).sum()) for p in model.parameters()))
        optimiser.step()
        history.append({"loss_model": loss_model.item(), "loss_slam": loss_slam.item(), "grad_norm": grad})
    return history


if __name__ == "__main__":
    for step, terms in enumerate(train()):
        print(f"step {step}: " + ", ".join(f"{k} {v:.5f}" for k, v in terms.items()))
