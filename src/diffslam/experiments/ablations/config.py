"""Parameters of the ablation stage: which factors of the SLAM loss to vary, one at a time, around the defaults.

Each factor names a dotted params key (e.g. `slam.icp.gate`) and the settings to try besides the key's
current value; every setting trains the ablated model (the `slam` variant) for each of `seeds` and evaluates
it. `base` holds overrides applied to every ablation run (e.g. fewer epochs), so the ablations stay cheap.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from diffslam.config.base import Section

Setting = bool | int | float | str


class AblationFactor(Section):
    """One factor: the params key it sets and the settings tried besides the current value."""

    key: str = Field(description="the dotted params key varied")
    values: list[Setting] = Field(min_length=1, description="the settings tried (the current value is added)")


def _default_factors() -> dict[str, AblationFactor]:
    return {
        "gamma": AblationFactor(key="gndnet.training.gamma", values=[1.0, 10.0]),
        "k": AblationFactor(key="gndnet.training.slam_every", values=[1]),
        "warmup": AblationFactor(key="gndnet.training.warmup_epochs", values=[0]),
        "gate": AblationFactor(key="slam.icp.gate", values=["paper", "accept"]),
        "backward": AblationFactor(key="slam.icp.backward", values=["unroll", "implicit"]),
        "selection": AblationFactor(key="gndnet.selection.mode", values=["hard", "soft"]),
        "loss_mode": AblationFactor(key="slam.loss.mode", values=["waypoint", "relative_se2"]),
    }


def _default_base() -> dict[str, Setting]:
    """A shorter GndNet schedule than the main runs (4 epochs: the SLAM loss in the third, the last one
    model-only), so that the runs of the default set cost about one main run each."""
    return {"gndnet.training.epochs": 4, "gndnet.training.warmup_epochs": 1, "gndnet.training.slam_every": 2}


class AblationsParams(Section):
    """One factor at a time around the values above; the slam variant of `model`."""

    model: Literal["gndnet"] = Field("gndnet", description="the model whose slam variant is ablated")
    seeds: list[int] = Field(default_factory=lambda: [0], min_length=1, description="one run per seed and setting")
    base: dict[str, Setting] = Field(default_factory=_default_base, description="dotted key -> value set in every "
                                     "ablation run: a shorter schedule than the main runs")
    factors: dict[str, AblationFactor] = Field(default_factory=_default_factors, description="name -> the params "
                                               "key varied and its settings (the current value is added)")
