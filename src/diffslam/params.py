"""`Params`, all of `params.yaml`: the core's sections (`diffslam.config`) and each experiment's
(`diffslam.experiments.<name>.config`), composed into one model.

It stands above both, so that the core sections and the models' sizes import nothing from the experiments;
an experiment adds its section here (one line), and its key to `params.yaml`. Unknown or mistyped keys are
errors that name the file and the key.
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
