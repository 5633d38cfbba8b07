"""The core's part of `params.yaml`: its sections (`runtime`, `data`, `slam`) and the composing of the whole
file's model from them and the experiments' sections.

The whole model, `Params`, is assembled by the experiments' catalogue (`diffslam.experiments.catalogue`), which
hands every experiment's sections to `compose_params`: this module imports no experiment, so that the core
stands below them. Unknown or mistyped keys are errors that name the file and the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TypeVar

from pydantic import create_model

from diffslam.config.base import Section, read_yaml, validate
from diffslam.config.data import DataParams
from diffslam.config.runtime import RuntimeParams
from diffslam.config.slam import SlamParams
from diffslam.errors import ParamsError

P = TypeVar("P", bound=Section)
CORE_SECTIONS: dict[str, type[Section]] = {"runtime": RuntimeParams, "data": DataParams, "slam": SlamParams}
"""The core's sections, first in `params.yaml`: the machine, the data sets and the shared odometry."""


def compose_params(sections: Mapping[str, type[Section]], module: str) -> type[Section]:
    """The model of a whole params file: the core's sections, then `sections` (params.yaml key -> its schema, in
    the file's order), each defaulting to its schema's defaults; `module` is where the model is bound (its
    `__module__`, for pickling by reference). A key that the core or another section already holds is an error."""
    taken = [key for key in sections if key in CORE_SECTIONS]
    if taken:
        raise ParamsError(f"params sections {taken} are the core's (runtime, data, slam): rename them")
    fields = {key: (schema, schema()) for key, schema in {**CORE_SECTIONS, **sections}.items()}
    return create_model("Params", __base__=Section, __module__=module,
                        __doc__="All of `params.yaml`: the core's sections, then each experiment's.", **fields)


def read_params(model: type[P], path: str | Path) -> P:
    """Read and validate the parameter file `path` as `model`; `ParamsError` naming the file and key on any
    problem."""
    return validate(model, read_yaml(path), str(path))
