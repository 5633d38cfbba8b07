"""A toy experiment that the end-to-end tests add to a clone by the README's "Adding a model" recipe: a constant
fitted to a small synthetic series through the experiment flow (gamma on its validation split, both variants,
its table, stages and report: `tests/pipeline/conftest.py`).

The package's `__init__` holds its params section, which the catalogue reads (a larger model keeps it in
`config.py`, as the built-in ones do); `tables.py` declares its table, `experiment.py` its steps and commands.
"""

from __future__ import annotations

from pydantic import Field

from diffslam.config.base import Section
from diffslam.config.training import OptimiserParams, TrainingParams


class ToyParams(Section):
    """The `toy` section of params.yaml."""

    seeds: list[int] = Field(default_factory=lambda: [0], description="seeds of each variant's runs")
    samples: int = Field(16, ge=2, description="values of each split of the synthetic series")
    noise: float = Field(0.5, gt=0, description="standard deviation of the series about its level")
    training: TrainingParams = TrainingParams(
        epochs=3, warmup_epochs=1, slam_every=1, gamma="auto", gamma_grid=[0.1, 1.0], batch_size=4,
        optimiser=OptimiserParams(lr=0.05, momentum=0.0, weight_decay=0.0))
