"""Figure samples for the reports, drawn from trained models by a pipeline stage (never inside a notebook).

Each experiment's `figures` module runs the seed-`seed` models of both variants on the first frames of the
first test sequence and saves small arrays to one `.npz` file that its report notebook draws; this module
holds the writer they share.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from diffslam.atomic import atomic_write

log = logging.getLogger(__name__)


def save_samples(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    """Write `arrays` (name -> array) as one compressed `.npz` atomically."""
    out = atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays))
    log.info("figure samples %s written to %s", sorted(arrays), path)
    return out
