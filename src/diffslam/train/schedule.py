"""When the SLAM loss is on, and the optimiser with its step-decay learning rate.

Epochs are numbered from 1. The SLAM loss is on in epoch e when the run uses it, e > warmup_epochs and
(e - warmup_epochs) is a multiple of slam_every: GndNet's 150 epochs, warm-up 15, k = 5 give the
paper's 27 SLAM epochs (20, 25, ..., 150).

The schedule's epochs are *window epochs* for both variants: the SLAM run adds its term there, and the
baseline (the matched control) trains on the same windows of contiguous frames with the term's weight at 0,
so that the two variants see the same batches in the same order. `last_model_only` (what `fit` asks for
when it has no validator to pick a checkpoint) drops a window epoch that falls on the final epoch, so that
both variants are evaluated after a model-only epoch, never right after a SLAM epoch.
"""

from __future__ import annotations

import torch

from diffslam.config.training import OptimiserParams, TrainingParams


def is_window_epoch(epoch: int, training: TrainingParams, *, last_model_only: bool = False) -> bool:
    """Whether epoch `epoch` (1-based) is on the SLAM schedule: it trains on windows of contiguous frames
    in both variants (and adds gamma * L_slam in the SLAM variant)."""
    after = epoch - training.warmup_epochs
    if last_model_only and epoch == training.epochs:
        return False
    return after > 0 and after % training.slam_every == 0


def is_slam_epoch(epoch: int, training: TrainingParams, use_slam: bool, *, last_model_only: bool = False) -> bool:
    """Whether epoch `epoch` (1-based) adds gamma * L_slam to the loss."""
    return use_slam and is_window_epoch(epoch, training, last_model_only=last_model_only)


def slam_epochs(training: TrainingParams, use_slam: bool, *, last_model_only: bool = False) -> list[int]:
    """All SLAM epochs of a run (1-based)."""
    return [e for e in range(1, training.epochs + 1)
            if is_slam_epoch(e, training, use_slam, last_model_only=last_model_only)]


def build_optimiser(
    parameters, config: OptimiserParams
) -> tuple[torch.optim.Optimizer, torch.optim.lr_scheduler.LRScheduler]:
    """SGD (with momentum) or Adam, and a StepLR stepped once per epoch. Adam runs its fused kernel (one pass
    over each tensor, CPU and CUDA alike): on the range-image autoencoder it cut a training step by a quarter."""
    params = [p for p in parameters if p.requires_grad]
    if config.name == "sgd":
        opt: torch.optim.Optimizer = torch.optim.SGD(
            params, lr=config.lr, momentum=config.momentum, weight_decay=config.weight_decay)
    else:
        opt = torch.optim.Adam(params, lr=config.lr, weight_decay=config.weight_decay, fused=True)
    return opt, torch.optim.lr_scheduler.StepLR(opt, step_size=config.lr_step_epochs, gamma=config.lr_decay)
