"""DSLR's figure samples of the first test frames: `dynamic`, `baseline`, `slam`, `static` (F, h, w) planar
distance of the polar range images in metres (0 where no return), and `dynamic_mask` (F, h, w) 1 where the pair
differs by more than `dslr.model.mask_tolerance_m` (what the translation must change)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from diffslam.config.runtime import RuntimeParams
from diffslam.data.benchmark import open_set
from diffslam.experiments.common.figures import save_samples
from diffslam.experiments.common.paths import VARIANTS
from diffslam.experiments.dslr.config import DSLRParams
from diffslam.experiments.dslr.evaluation import translate
from diffslam.experiments.dslr.pipeline import dslr_splits, load_translator
from diffslam.experiments.range_images.config import PreprocessParams
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.models.inpainting import dynamic_mask_target
from diffslam.train import resolve_device


@torch.no_grad()
def dslr_range_samples(dslr: DSLRParams, pre: PreprocessParams, runtime: RuntimeParams, root: str | Path,
                       dataset: str, run_dirs: dict[str, Path], out: str | Path, frames: int = 2) -> Path:
    """Dynamic input, DSLR's translations by both variants and the true static scan of the first test frames of
    `dataset` under `root` (`data.root`), preprocessed by `pre` (`range_images.preprocess`); the mask's tolerance
    is `dslr.model.mask_tolerance_m`, the device `runtime`'s."""
    device = resolve_device(runtime)
    bench = open_set(root, dataset)
    _, test = dslr_splits(bench, dataset)
    sequences = load_sequences(bench, test[:1])
    arrays: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        model, meta = load_translator(run_dirs[variant], device)
        data = build_range_sequences(sequences, bench.projection, pre.crop[dataset],
                                     pre, meta["scale_m"], frames)
        dynamic, static, _ = data.sequence(test[0])
        scale = data.layout.scale_m
        arrays["dynamic"], arrays["static"] = scale * dynamic[:, 0].numpy(), scale * static[:, 0].numpy()
        arrays[variant] = scale * translate(model, dynamic)[:, 0].numpy()
        mask = dynamic_mask_target(dynamic, static, dslr.model.mask_tolerance_m / scale)
        arrays["dynamic_mask"] = mask[:, 0].numpy()
    return save_samples(out, {k: arrays[k] for k in ("dynamic", "baseline", "slam", "static", "dynamic_mask")})
