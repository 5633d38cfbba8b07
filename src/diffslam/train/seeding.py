"""Seeding python, numpy and torch, per run and per epoch.

Every epoch starts from a seed derived from (run seed, epoch), so an epoch's shuffling and any random
layer draw the same numbers whether the run went through uninterruptedly or was resumed from the
previous epoch's checkpoint; no random-generator state has to be checkpointed.
"""

from __future__ import annotations

import random

import numpy as np
import torch


def derive_seed(seed: int, epoch: int) -> int:
    """A 31-bit seed for `epoch` of the run seeded `seed` (distinct for distinct pairs in practice)."""
    return int(np.random.SeedSequence([seed, epoch]).generate_state(1)[0] & 0x7FFFFFFF)


def seed_everything(seed: int) -> torch.Generator:
    """Seed python, numpy and torch's global generators; return a fresh CPU torch generator seeded alike."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    return torch.Generator().manual_seed(seed)
