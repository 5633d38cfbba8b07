"""The project's parameters: one pydantic section per pipeline concern, composed into `Params`.

`params.yaml` at the repository root holds one top-level key per section (DVC tracks each stage's
section). Each section's model lives in its own module; unknown or mistyped keys are errors that name
the file and the key.

`Params` and `load_params` are defined in `diffslam.config.params` and loaded on first use (PEP 562), so
that importing `diffslam.config.base` from an experiment's config module does not import that module
back through `Params`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from diffslam.config.base import DEFAULT_PARAMS, Section

if TYPE_CHECKING:
    from diffslam.config.params import Params, load_params

__all__ = ["DEFAULT_PARAMS", "Params", "Section", "load_params"]


def __getattr__(name: str):
    if name in ("Params", "load_params"):
        from diffslam.config import params

        return getattr(params, name)
    raise AttributeError(f"module 'diffslam.config' has no attribute {name!r}")
