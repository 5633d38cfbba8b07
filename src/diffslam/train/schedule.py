"""When the SLAM loss is on, and the optimiser with its step-decay learning rate.

Epochs are numbered from 1. The SLAM loss is on in epoch e when the run uses it, e > warmup_epochs and
(e - warmup_epochs) is a multiple of slam_every: GndNet's 150 epochs, warm-up 15, k = 5 give the
paper's 27 SLAM epochs (20, 25, ..., 150).
"""

from __future__ import annotations

import torch

from diffslam.config.training import OptimiserParams, TrainingParams


def is_slam_epoch(epoch: int, training: TrainingParams, use_slam: bool) -> bool:
    """Whether epoch `epoch` (1-based) adds gamma * L_slam to the loss."""
    after = epoch - training.warmup_epochs
    return use_slam and after > 0 and after % training.slam_every == 0


def slam_epochs(training: TrainingParams, use_slam: bool) -> list[int]:
    """All SLAM epochs of a run (1-based)."""
    return [e for e in range(1, training.epochs + 1) if is_slam_epoch(e, training, use_slam)]


def build_optimiser(
    parameters, config: OptimiserParams
) -> tuple[torch.optim.Optimizer, torch.optim.lr_scheduler.LRScheduler]:
    """SGD (with momentum) or Adam, and a StepLR stepped once per epoch."""
    params = [p for p in parameters if p.requires_grad]
    if config.name == "sgd":
        opt: torch.optim.Optimizer = torch.optim.SGD(
            params, lr=config.lr, momentum=config.momentum, weight_decay=config.weight_decay)
    else:
        opt = torch.optim.Adam(params, lr=config.lr, weight_decay=config.weight_decay)
    return opt, torch.optim.lr_scheduler.StepLR(opt, step_size=config.lr_step_epochs, gamma=config.lr_decay)
