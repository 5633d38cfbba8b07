"""Checkpoints, written atomically (a killed run leaves the previous epoch's file, never a partial one).

A run folder holds `checkpoint.pt` (everything to resume after the last finished epoch: model,
optimiser, scheduler, curves so far, run identity) and, when the run is complete, `model.pt`
(the final model's weights and the run's metadata, what evaluation loads).
"""

from __future__ import annotations

from pathlib import Path

import torch

from diffslam.atomic import atomic_path
from diffslam.errors import DataError

CHECKPOINT = "checkpoint.pt"
FINAL_MODEL = "model.pt"


def save(obj: dict, path: str | Path) -> Path:
    """torch.save `obj` to `path` atomically."""
    with atomic_path(path) as tmp:
        torch.save(obj, tmp)
    return Path(path)


def load(path: str | Path, device: torch.device | str | None = None) -> dict:
    """Load a checkpoint or final model saved by `save`, tensors onto `device` (None: where they were saved);
    `DataError` if missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such checkpoint")
    try:
        return torch.load(path, map_location=device, weights_only=False)
    except Exception as err:  # torch raises many types for a corrupt file
        raise DataError(f"{path}: not a readable checkpoint ({err})") from None


def load_model_state(run_dir: str | Path, device: torch.device | str | None = None) -> tuple[dict, dict]:
    """(state_dict, meta) of a finished run's `model.pt`."""
    obj = load(Path(run_dir) / FINAL_MODEL, device)
    return obj["state_dict"], obj["meta"]
