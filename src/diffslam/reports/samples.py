"""Figure samples for the reports, drawn from trained models by a pipeline stage (never inside a notebook).

Each writer runs the seed-`seed` models of both variants on the first `frames` frames of the first test
sequence and saves small arrays to one `.npz` file that a report notebook draws:

- GndNet: `true`, `baseline`, `slam` (F, nx, ny) elevation grids in metres (sensor frame; NaN where unknown).
- DSLR: `dynamic`, `baseline`, `slam`, `static` (F, h, w) planar-distance channel of the polar range images
  (normalised units of the preprocessing; 0 where no return).
- AE_lidar: `input`, `baseline`, `slam` (F, h, w), the same channel.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import torch

from diffslam.atomic import atomic_write
from diffslam.config import Params
from diffslam.data.benchmark import open_set
from diffslam.train import resolve_device

log = logging.getLogger(__name__)
VARIANTS = ("baseline", "slam")


def _save(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    out = atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays))
    log.info("figure samples %s written to %s", sorted(arrays), path)
    return out


@torch.no_grad()
def gndnet_elevation_samples(params: Params, run_dirs: dict[str, Path], out: str | Path, frames: int = 2) -> Path:
    """True and predicted elevation grids of the first test frames; `run_dirs`: variant -> run folder."""
    from diffslam.experiments.gndnet.frames import pillar_batch
    from diffslam.experiments.gndnet.pipeline import load_frames, load_gndnet, open_gndnet_set

    device = resolve_device(params.runtime)
    bset = open_gndnet_set(params)
    arrays: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        model, gndnet, _ = load_gndnet(run_dirs[variant], device)
        test, _ = load_frames(bset, bset.split("test")[:1], gndnet, 1, device)
        test = test[:frames]
        arrays["true"] = torch.stack([f.elevation for f in test]).cpu().numpy()
        arrays[variant] = model(pillar_batch(test, gndnet.grid)).cpu().numpy()
    return _save(out, arrays)


@torch.no_grad()
def dslr_range_samples(params: Params, dataset: str, run_dirs: dict[str, Path], out: str | Path,
                       frames: int = 2) -> Path:
    """Dynamic input, DSLR's translations by both variants and the true static scan of the first test frames."""
    from diffslam.experiments.dslr.evaluation import translate
    from diffslam.experiments.dslr.pipeline import dslr_splits, load_translator
    from diffslam.experiments.range_images.data import build_range_sequences, load_sequences

    device = resolve_device(params.runtime)
    bench = open_set(params.data.root, dataset)
    _, test = dslr_splits(bench, dataset)
    sequences = load_sequences(bench, test[:1])
    arrays: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        model, meta = load_translator(run_dirs[variant], device)
        data = build_range_sequences(sequences, bench.projection, params.dslr.preprocess.crop[dataset],
                                     params.dslr.preprocess, meta["scale_m"], frames)
        dynamic, static, _ = data.sequence(test[0])
        arrays["dynamic"], arrays["static"] = dynamic[:, 0].numpy(), static[:, 0].numpy()
        arrays[variant] = translate(model, dynamic)[:, 0].numpy()
    return _save(out, {k: arrays[k] for k in ("dynamic", "baseline", "slam", "static")})


@torch.no_grad()
def ae_range_samples(params: Params, run_dirs: dict[str, Path], out: str | Path, frames: int = 2) -> Path:
    """The autoencoder's input scans and their reconstructions by both variants, first test frames."""
    from diffslam.experiments.ae.pipeline import load_autoencoder, reconstruct
    from diffslam.experiments.range_images.data import build_range_sequences, load_sequences

    ae = params.ae
    device = resolve_device(params.runtime)
    bench = open_set(params.data.root, ae.dataset)
    name = bench.split("test")[0]
    sequences = load_sequences(bench, [name])
    arrays: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        model, meta = load_autoencoder(run_dirs[variant], device)
        data = build_range_sequences(sequences, bench.projection, ae.preprocess.crop[ae.dataset], ae.preprocess,
                                     meta["scale_m"], frames)
        dynamic, static, _ = data.sequence(name)
        images = dynamic if ae.scans == "dynamic" else static
        arrays["input"] = images[:, 0].numpy()
        arrays[variant] = reconstruct(model, images)[:, 0].numpy()
    return _save(out, {k: arrays[k] for k in ("input", "baseline", "slam")})
