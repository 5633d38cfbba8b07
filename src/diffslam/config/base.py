"""Loading `params.yaml` into validated pydantic models, with errors that name the file and the key."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from diffslam.errors import ParamsError

M = TypeVar("M", bound=BaseModel)
DEFAULT_PARAMS = Path("params.yaml")
"""The parameter file every command reads unless given `--params`."""


class Section(BaseModel):
    """Base of every params section: unknown keys are errors, so a typo never passes silently."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def _known_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """The field names valid at `loc` (a pydantic error location) of `model`, for did-you-mean hints."""
    current: Any = model
    for part in loc[:-1]:
        field = getattr(current, "model_fields", {}).get(part) if isinstance(part, str) else None
        if field is None:
            return []
        current = field.annotation
    return list(getattr(current, "model_fields", {}))


def _format_errors(source: str, model: type[BaseModel], err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        key = ".".join(str(p) for p in e["loc"])
        if e["type"] == "extra_forbidden":
            hint = difflib.get_close_matches(str(e["loc"][-1]), _known_keys(model, e["loc"]), n=1)
            msg = "unknown key" + (f" (did you mean '{hint[0]}'?)" if hint else "")
        else:
            msg = e["msg"]
        lines.append(f"{source}: {key}: {msg}")
    return "; ".join(lines)


def validate(model: type[M], values: dict, source: str) -> M:
    """Build `model` from `values`; a `ParamsError` naming `source` and each bad key otherwise."""
    try:
        return model.model_validate(values)
    except ValidationError as err:
        raise ParamsError(_format_errors(source, model, err)) from None


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; a `ParamsError` naming the file when it is missing or not a mapping."""
    path = Path(path)
    if not path.is_file():
        raise ParamsError(f"{path}: no such parameter file")
    try:
        values = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ParamsError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(values, dict):
        raise ParamsError(f"{path}: expected a mapping of sections at the top level")
    return values
