"""Parameters of the toy experiment: its seeds and the size and noise of its synthetic series."""

from __future__ import annotations

from pydantic import Field

from diffslam.config.base import Section


class ToyParams(Section):
    """The `toy` section of params.yaml."""

    seeds: list[int] = Field(default_factory=lambda: [0])
    samples: int = Field(16, ge=2, description="values of each split of the synthetic series")
    noise: float = Field(0.5, gt=0, description="standard deviation of the series about its level")
