"""Whether this process runs as a rank of a torchrun launch: the one fact both the launcher and the
process-group set-up read (kept apart so that neither imports the other)."""

from __future__ import annotations

import os

TORCHRUN_ENV = ("RANK", "WORLD_SIZE", "LOCAL_RANK")
"""The environment variables torchrun (or any launcher, e.g. SLURM via torchrun) sets for every rank."""


def under_torchrun() -> bool:
    """Whether this process was started by torchrun (or any launcher setting RANK/WORLD_SIZE/LOCAL_RANK)."""
    return all(key in os.environ for key in TORCHRUN_ENV)
