"""Loading `params.yaml` into validated pydantic models, with errors that name the file and the key (the YAML
itself is read by `diffslam.params_file.read_yaml`, re-exported here)."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from diffslam.errors import ParamsError
from diffslam.params_file import read_yaml

M = TypeVar("M", bound=BaseModel)
__all__ = ["DEFAULT_PARAMS", "Section", "read_yaml", "validate"]
DEFAULT_PARAMS = Path("params.yaml")
"""The parameter file every command reads unless given `--params`."""


class Section(BaseModel):
    """Base of every params section: unknown keys are errors, so a typo never passes silently, and every float
    (a field, or an item of a tuple, list or mapping) must be finite: a NaN or inf learning rate, gamma or angle
    would otherwise run to the end and produce a silently wrong model."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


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
    errors = err.errors()
    # a non-finite value of a union such as `float | "auto"` fails every branch: report only its finite check
    not_finite = {e["loc"][:-1] for e in errors if e["type"] == "finite_number" and e["loc"][-1] == "float"}
    for e in errors:
        if e["loc"][:-1] in not_finite and e["type"] != "finite_number":
            continue
        key = ".".join(str(p) for p in e["loc"])
        if e["type"] == "extra_forbidden":
            hint = difflib.get_close_matches(str(e["loc"][-1]), _known_keys(model, e["loc"]), n=1)
            msg = "unknown key" + (f" (did you mean '{hint[0]}'?)" if hint else "")
        elif e["type"] == "finite_number":
            key = ".".join(str(p) for p in e["loc"] if p != "float")  # the union branch of e.g. `float | "auto"`
            msg = f"must be a finite number, got {e['input']}"
        elif e["type"] == "value_error":  # a validator's own message, without pydantic's prefix
            msg = str(e["ctx"]["error"]) if "error" in e.get("ctx", {}) else e["msg"].removeprefix("Value error, ")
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
