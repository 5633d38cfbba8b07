"""Training-time augmentation of polar range images: a mirror image and a small yaw, drawn per frame.

A 360-degree scan mirrored left to right (column j -> w - 1 - j) is the scan of the mirrored street, and a
circular shift of its columns is the same street seen with the sensor turned by a few degrees about its
vertical axis: both are scans the sensor could have taken, so the model sees more scenes than the training
set holds without leaving its distribution (a shift of +-8 of 256 columns is +-11 degrees of yaw; larger turns
would put the street sideways, which no test scan shows). Inputs and targets of a pair get the same transform.
Baseline batches only: SLAM windows stay as recorded, since their reference trajectories are cached for the
scans as they are (and a window must be transformed as one).
"""

from __future__ import annotations

import torch

from diffslam.experiments.range_images.config import AugmentParams


def draw_transforms(count: int, params: AugmentParams, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """(count,) bool mirror flags (probability 1/2 when `params.mirror`, else none) and (count,) integer column
    shifts uniform in [-max_shift_columns, max_shift_columns], from `generator` (so runs are reproducible)."""
    mirror = torch.rand(count, generator=generator) < 0.5
    if not params.mirror:
        mirror = torch.zeros(count, dtype=torch.bool)
    s = params.max_shift_columns
    shift = torch.randint(-s, s + 1, (count,), generator=generator)
    return mirror, shift


def column_index(mirror: torch.Tensor, shift: torch.Tensor, width: int) -> torch.Tensor:
    """(B, width) source column of every output column: shift by `shift` (circular), then mirror where set."""
    cols = torch.arange(width, device=shift.device)
    cols = torch.where(mirror.to(shift.device)[:, None], width - 1 - cols, cols)
    return (cols - shift[:, None]) % width


def apply_transforms(images: torch.Tensor, mirror: torch.Tensor, shift: torch.Tensor) -> torch.Tensor:
    """(B, C, h, w) images with each frame's mirror and column shift applied (one gather, differentiable)."""
    b, c, h, w = images.shape
    index = column_index(mirror, shift.to(images.device), w)
    return images.gather(-1, index[:, None, None, :].expand(b, c, h, w))
