"""`Params`, all of `params.yaml`: the core's sections and each experiment's, composed into one model.

It lives apart from the package's `__init__` so that an experiment's config module, which builds on
`diffslam.config.base`, can be imported first without importing itself back through `Params`.
"""

from __future__ import annotations

from pathlib import Path

from diffslam.config.base import DEFAULT_PARAMS, Section, read_yaml, validate
from diffslam.config.data import DataParams
from diffslam.config.runtime import RuntimeParams
from diffslam.config.slam import SlamParams
from diffslam.experiments.ablations.config import AblationsParams
from diffslam.experiments.ae.config import AEParams
from diffslam.experiments.dslr.config import DSLRParams, NavigationParams
from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.range_images.config import RangeImageParams


class Params(Section):
    """All of `params.yaml`."""

    runtime: RuntimeParams = RuntimeParams()
    data: DataParams = DataParams()
    slam: SlamParams = SlamParams()
    gndnet: GndNetParams = GndNetParams()
    range_images: RangeImageParams = RangeImageParams()
    dslr: DSLRParams = DSLRParams()
    ae: AEParams = AEParams()
    navigation: NavigationParams = NavigationParams()
    ablations: AblationsParams = AblationsParams()


def load_params(path: str | Path = DEFAULT_PARAMS) -> Params:
    """Read and validate a parameter file; `ParamsError` naming the file and key on any problem."""
    return validate(Params, read_yaml(path), str(path))
