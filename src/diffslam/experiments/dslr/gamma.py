"""DSLR's gamma on the validation block: stage 3's short sweep on CARLA-64, scored by the Chamfer distance.

DSLR trains stage 3 on three sets with one `dslr.training` section, so one gamma is chosen, on CARLA-64's
validation block (its `val` split, run 08, which no DSLR stage trains on), from the seed-0 stages 1-2 run of
CARLA-64, by the experiment flow (`diffslam.experiments.common.flow.select_gamma` on stage 3's steps):
`diffslam.train.gamma.sweep_gamma`'s shared warm-up, then one SLAM and one model-only epoch per gamma; the
metric is DSLR's Chamfer distance between the translations of the first `dslr.max_eval_frames` dynamic scans of
each validation run and their paired static scans (as `evaluate_dslr_chamfer` on the test runs).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import nn

from diffslam.config.slam import SlamParams
from diffslam.data.benchmark import open_set
from diffslam.errors import DataError
from diffslam.experiments.common.flow import ModelSteps
from diffslam.experiments.dslr.config import DSLRParams
from diffslam.experiments.dslr.evaluation import translate
from diffslam.experiments.dslr.pipeline import AdversarialTask, adversarial_steps
from diffslam.experiments.range_images.config import PreprocessParams, RangeImageParams
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.experiments.range_images.losses import chamfer_per_scan

GAMMA_DATASET = "carla64"
"""The set whose validation block chooses DSLR's gamma (the one DSLR set with a `val` split)."""


def validation_chamfer(dslr: DSLRParams, pre: PreprocessParams, root: str | Path, scale_m: float,
                       dataset: str = GAMMA_DATASET) -> Callable[[nn.Module], float]:
    """The metric of a DSLR model on `dataset`'s `val` runs (module docstring) under `root` (`data.root`),
    preprocessed by `pre` (`range_images.preprocess`) with the training scale `scale_m`."""
    frames = dslr.max_eval_frames
    bench = open_set(root, dataset)
    names = list(bench.split("val"))
    if not names:
        raise DataError(f"{bench.path}: no `val` split for DSLR's gamma selection")
    data = build_range_sequences(load_sequences(bench, names, frames), bench.projection, pre.crop[dataset], pre,
                                 scale_m, frames)

    def chamfer(model: nn.Module) -> float:
        modes = {module: module.training for module in model.modules()}  # frozen parts keep their own mode
        model.eval()
        value = float(np.mean(chamfer_per_scan(translate(model, data.dynamic), data.static, data.layout)))
        for module, mode in modes.items():
            module.train(mode)
        return value

    return chamfer


def gamma_steps(dslr: DSLRParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path,
                pretrained: str | Path) -> ModelSteps:
    """Stage 3's steps for the gamma-selection stage (`diffslam.experiments.common.flow.select_gamma`): on
    CARLA-64 from its stages 1-2 run `pretrained` (seed 0), scored on its validation block. The sections are
    `diffslam.experiments.dslr.pipeline.train_adversarial`'s."""

    def validation(task: AdversarialTask, meta: dict, device: torch.device) -> Callable[[nn.Module], float]:
        chamfer = validation_chamfer(dslr, ranges.preprocess, root, meta["scale_m"])
        return lambda _: chamfer(task.dslr)  # the whole DSLR, of which the task trains a part

    return adversarial_steps(dslr, ranges, slam, root, GAMMA_DATASET, pretrained, validation)
