"""GndNet's figure samples: `true`, `baseline`, `slam` (F, nx, ny) elevation grids in metres (sensor frame;
NaN where unknown) of the first test frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from diffslam.config.runtime import RuntimeParams
from diffslam.experiments.common.figures import save_samples
from diffslam.experiments.common.paths import VARIANTS
from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.gndnet.frames import pillar_batch
from diffslam.experiments.gndnet.pipeline import load_frames, load_gndnet, open_gndnet_set
from diffslam.train import resolve_device


@torch.no_grad()
def gndnet_elevation_samples(section: GndNetParams, runtime: RuntimeParams, root: str | Path,
                             run_dirs: dict[str, Path], out: str | Path, frames: int = 2) -> Path:
    """True and predicted elevation grids of the first test frames of `section.dataset` under `root`
    (`data.root`), each run with its own gndnet params; `run_dirs`: variant -> run folder."""
    device = resolve_device(runtime)
    bset = open_gndnet_set(section, root)
    arrays: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        model, gndnet, _ = load_gndnet(run_dirs[variant], device)
        test, _ = load_frames(bset, bset.split("test")[:1], gndnet, 1, device)
        test = test[:frames]
        arrays["true"] = torch.stack([f.elevation for f in test]).cpu().numpy()
        arrays[variant] = model(pillar_batch(test, gndnet.grid)).cpu().numpy()
    return save_samples(out, arrays)
