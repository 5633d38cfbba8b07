"""The `TrainTask` (see `diffslam.train`) of models that map polar range images to polar range images.

AE_lidar (input = target) and DSLR's stages (dynamic -> static) share it. Baseline epochs draw shuffled
minibatches of single frames, each mirrored and turned at random (`augment`, inputs and targets alike);
SLAM epochs draw non-overlapping windows of `slam.window` contiguous frames (`slam.windows_per_batch` per
batch, at most `slam.max_windows_per_epoch` per epoch, in shuffled order, not augmented), on which
the model loss is computed over all the window's frames and L_slam over each window.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import torch
from torch import nn

from diffslam.config.slam import SlamParams
from diffslam.errors import DataError
from diffslam.experiments.range_images.augment import apply_transforms, draw_transforms
from diffslam.experiments.range_images.config import AugmentParams, SlamBranchParams
from diffslam.experiments.range_images.data import RangeSequences
from diffslam.experiments.range_images.losses import (
    RECONSTRUCTION_LOSSES,
    range_slam_loss,
    reconstruction_loss,
    reference_trajectories,
)
from diffslam.slam.reference import cached_references, fingerprint, tensor_digest

REFERENCE_CHUNK = 32
"""Windows per batched odometry call when the reference trajectories are computed."""
REFERENCES_FILE = "references.npz"
"""The reference-trajectory cache's name inside a SLAM training stage's run folder (a part of its output)."""


class RangeTask:
    """Trains `model` so that `forward(inputs[i])` reconstructs `targets[i]` (`reconstruction`: "l1" or "l2",
    `reconstruction_loss`; the curves' term is named after it), plus gamma * L_slam.

    model:   the trainable module (what the optimiser and checkpoints cover).
    forward: (B, 2, h, w) inputs -> (B, 2, h, w) predictions, through `model` (and any frozen parts).
    inputs, targets: (N, 2, h, w) normalised polar images on the training device; frames of `data.spans`
             index them for SLAM windows (frames beyond the spans are used by baseline batches only).
    branch:  how SLAM windows are drawn; slam: the SLAM loss's parameters with the branch's overrides
             already applied (`branch_slam_params`).
    """

    def __init__(self, model: nn.Module, forward: Callable[[torch.Tensor], torch.Tensor], inputs: torch.Tensor,
                 targets: torch.Tensor, data: RangeSequences, batch_size: int, branch: SlamBranchParams,
                 slam: SlamParams, augment: AugmentParams | None = None, reconstruction: str = "l1"):
        if reconstruction not in RECONSTRUCTION_LOSSES:
            raise ValueError(f"RangeTask: unknown reconstruction loss {reconstruction!r} {RECONSTRUCTION_LOSSES}")
        self.model = model
        self.reconstruction = reconstruction
        self.forward = forward
        self.inputs, self.targets = inputs, targets
        self.data, self.batch_size, self.branch, self.slam = data, batch_size, branch, slam
        self.augment = augment if augment is not None and (augment.mirror or augment.max_shift_columns) else None
        self._reference: dict[int, torch.Tensor] = {}

    def window_starts(self) -> torch.Tensor:
        """(M,) first frames of the non-overlapping windows of contiguous frames inside each sequence."""
        w = self.branch.window
        return torch.tensor([s for _, first, stop in self.data.spans for s in range(first, stop - w + 1, w)],
                            dtype=torch.long)

    def batches(self, slam: bool, generator: torch.Generator) -> Iterator[dict]:
        if not slam:
            order = torch.randperm(self.inputs.shape[0], generator=generator)
            for chunk in order.split(self.batch_size):
                if self.augment is None:
                    yield {"frames": chunk}
                else:
                    mirror, shift = draw_transforms(len(chunk), self.augment, generator)
                    yield {"frames": chunk, "mirror": mirror, "shift": shift}
            return
        starts = self.window_starts()
        order = starts[torch.randperm(len(starts), generator=generator)][: self.branch.max_windows_per_epoch]
        if len(order) == 0:
            raise DataError(f"no window of {self.branch.window} contiguous frames in the training sequences "
                            f"{[name for name, _, _ in self.data.spans]}: use more frames per sequence")
        for group in order.split(self.branch.windows_per_batch):
            yield {"windows": group}

    def extra_model_losses(self, inputs: torch.Tensor, targets: torch.Tensor, pred: torch.Tensor,
                           frames: torch.Tensor) -> dict:
        """Further terms of L_model from a batch's (augmented) inputs, targets and predictions and its frame
        indices (none here; DSLR's adversarial stage adds its adversarial loss, and its inpainting translator
        its mask and inpainting losses)."""
        return {}

    def losses(self, batch: dict, slam: bool) -> dict[str, torch.Tensor]:
        if "windows" in batch:
            starts = batch["windows"]
            window = self.branch.window
            frames = (starts[:, None] + torch.arange(window)[None, :]).flatten()
        else:
            frames = batch["frames"]
        device = self.inputs.device
        frames = frames.to(device)
        inputs, targets = self.inputs[frames], self.targets[frames]
        if "mirror" in batch:
            inputs = apply_transforms(inputs, batch["mirror"], batch["shift"])
            targets = apply_transforms(targets, batch["mirror"], batch["shift"])
        pred = self.forward(inputs)
        terms = {self.reconstruction: reconstruction_loss(pred, targets, self.reconstruction),
                 **self.extra_model_losses(inputs, targets, pred, frames)}
        terms["model"] = sum(terms.values())
        if slam:
            b = len(batch["windows"])
            k = min(b, self.branch.slam_windows_per_batch or b)
            windows = targets.view(b, -1, *targets.shape[1:])[:k]
            terms["slam"] = range_slam_loss(pred.view(b, -1, *pred.shape[1:])[:k], windows, self.data.layout,
                                            self.slam, self.branch.pixel_stride,
                                            self.references(batch["windows"][:k]))
        return terms

    def references_fingerprint(self) -> str:
        """What the reference trajectories depend on: the branch's ICP parameters, the layout, the pixel stride,
        the window length, the sequences' spans and the target images' bytes."""
        return fingerprint(self.slam, repr(self.data.layout), f"stride={self.branch.pixel_stride}",
                           f"window={self.branch.window}", repr(self.data.spans), tensor_digest(self.targets))

    def prepare_references(self, path: str | Path | None = None) -> None:
        """Compute (or read from the cache file `path`, None: not cached) the reference trajectories of every
        window of the training data, in batched odometry calls of `REFERENCE_CHUNK` windows. The targets are
        fixed, so the training entry points call this before the first SLAM epoch and no epoch pays for it."""
        window = self.branch.window

        def compute(starts: list[int]) -> torch.Tensor:
            targets = self.data.windows(starts, window, self.targets)
            return reference_trajectories(targets, self.data.layout, self.slam, self.branch.pixel_stride)

        self._reference = cached_references(path, self.references_fingerprint(), self.window_starts().tolist(),
                                            compute, REFERENCE_CHUNK)

    def references(self, starts: torch.Tensor) -> torch.Tensor:
        """(B, T, 4, 4) reference trajectories of the target windows starting at `starts` (computed for every
        window, uncached, on first use when `prepare_references` was not called)."""
        if not self._reference:
            self.prepare_references()
        device = self.targets.device
        return torch.stack([self._reference[int(k)] for k in starts]).to(device)
