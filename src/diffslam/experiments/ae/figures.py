"""AE_lidar's figure samples of the first test frames: `input` (also the target), `baseline`, `slam` (F, h, w)
planar distance of the polar range images in metres, and `dynamic_mask` (F, h, w) 1 where the dynamic and the
static scan differ by more than `dslr.model.mask_tolerance_m` (the actors the reconstruction must keep)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from diffslam.config.runtime import RuntimeParams
from diffslam.data.benchmark import open_set
from diffslam.experiments.ae.config import AEParams
from diffslam.experiments.ae.pipeline import load_autoencoder, reconstruct
from diffslam.experiments.common.figures import save_samples
from diffslam.experiments.common.paths import VARIANTS
from diffslam.experiments.range_images.config import PreprocessParams
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.models.inpainting import dynamic_mask_target
from diffslam.train import resolve_device


@torch.no_grad()
def ae_range_samples(ae: AEParams, pre: PreprocessParams, mask_tolerance_m: float, runtime: RuntimeParams,
                     root: str | Path, run_dirs: dict[str, Path], out: str | Path, frames: int = 2) -> Path:
    """The autoencoder's input scans and their reconstructions by both variants, first test frames of
    `ae.dataset` under `root` (`data.root`), preprocessed by `pre` (`range_images.preprocess`); the dynamic mask
    at `mask_tolerance_m` metres (`dslr.model.mask_tolerance_m`)."""
    device = resolve_device(runtime)
    bench = open_set(root, ae.dataset)
    name = bench.split("test")[0]
    sequences = load_sequences(bench, [name])
    arrays: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        model, meta = load_autoencoder(run_dirs[variant], device)
        data = build_range_sequences(sequences, bench.projection, pre.crop[ae.dataset], pre,
                                     meta["scale_m"], frames)
        dynamic, static, _ = data.sequence(name)
        images = dynamic if ae.scans == "dynamic" else static
        scale = data.layout.scale_m
        arrays["input"] = scale * images[:, 0].numpy()
        arrays[variant] = scale * reconstruct(model, images)[:, 0].numpy()
        mask = dynamic_mask_target(dynamic, static, mask_tolerance_m / scale)
        arrays["dynamic_mask"] = mask[:, 0].numpy()
    return save_samples(out, {k: arrays[k] for k in ("input", "baseline", "slam", "dynamic_mask")})
