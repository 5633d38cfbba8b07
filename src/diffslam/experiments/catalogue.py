"""The experiments, one line each: its package under `diffslam.experiments` and its sections of `params.yaml`.

This is the one registration point of an experiment. From it:
- `Params`, the model of all of `params.yaml`, is assembled (the core's sections, `diffslam.params`, then each
  entry's, in this order);
- `diffslam.experiments.declared` declares the tables and targets of every entry whose package has a `tables`
  module (the reports, the README's results block and the headline step read them);
- the command line imports every entry's `experiment` module, when it has one, which registers its commands
  (`diffslam.experiments.common.registry`).

It imports the experiments' schemas and nothing else of them (no table, command, model or pipeline): every stage
reads its parameters through it, and a stage must not depend on code it does not run (a table's caption must
not re-run a training stage).
"""

from __future__ import annotations

from pathlib import Path

from diffslam.config.base import DEFAULT_PARAMS, Section
from diffslam.experiments.ablations.config import AblationsParams
from diffslam.experiments.ae.config import AEParams
from diffslam.experiments.dslr.config import DSLRParams, NavigationParams
from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.range_images.config import RangeImageParams
from diffslam.params import compose_params, read_params

CATALOGUE: dict[str, dict[str, type[Section]]] = {
    "gndnet": {"gndnet": GndNetParams},
    "range_images": {"range_images": RangeImageParams},
    "dslr": {"dslr": DSLRParams, "navigation": NavigationParams},
    "ae": {"ae": AEParams},
    "slam_branch": {},
    "ablations": {"ablations": AblationsParams},
}
"""Experiment (its package) -> its params.yaml sections (key -> schema), in the order of the tables and of the
file. `range_images` holds what AE_lidar and DSLR share; `slam_branch` has no section of its own."""

Params = compose_params({key: schema for sections in CATALOGUE.values() for key, schema in sections.items()},
                        __name__)


def load_params(path: str | Path = DEFAULT_PARAMS) -> Params:
    """Read and validate a parameter file; `ParamsError` naming the file and key on any problem."""
    return read_params(Params, path)
