"""Property tests of the params loader: every float of every section (a field, an item of a tuple or list, a
branch of a union such as `float | "auto"`), found by walking the models, is refused naming its key when NaN or
inf, and any finite value either loads as given or is a one-line `ParamsError`, never another exception.

Bounded like the readers' property tests (derandomised, a fixed number of examples, no example database:
`helpers.properties`).
"""

from __future__ import annotations

import math
import tempfile
import types
import typing
from pathlib import Path

import pytest
import yaml
from helpers.properties import bounded
from hypothesis import given
from hypothesis import strategies as st
from pydantic import BaseModel

from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params, load_params

BOUNDED = bounded(300)


def _models(annotation) -> list[type[BaseModel]]:
    return [a for a in typing.get_args(annotation) if isinstance(a, type) and issubclass(a, BaseModel)]


def float_fields(model: type[BaseModel], prefix: str = "") -> list[tuple[str, str]]:
    """(dotted key, kind) of every float the params models hold: kind 'float', 'tuple' (a tuple of floats) or
    'list' (a list of floats)."""
    found = []
    for name, field in model.model_fields.items():
        key, annotation = prefix + name, field.annotation
        origin, args = typing.get_origin(annotation), typing.get_args(annotation)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            found += float_fields(annotation, key + ".")
        elif annotation is float or (origin in (typing.Union, types.UnionType) and float in args):
            found.append((key, "float"))
        elif origin is tuple and float in args:
            found.append((key, "tuple"))
        elif origin is list and float in args:
            found.append((key, "list"))
        for sub in _models(annotation) if origin in (typing.Union, types.UnionType) else []:
            found += float_fields(sub, key + ".")
    return found


FIELDS = float_fields(Params)


def _document(key: str, kind: str, value: float) -> dict:
    leaf: object = {"float": value, "tuple": [value, value], "list": [value]}[kind]
    for part in reversed(key.split(".")):
        leaf = {part: leaf}
    return leaf


def _load(key: str, kind: str, value: float) -> Params:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "p.yaml"
        path.write_text(yaml.safe_dump(_document(key, kind, value)))
        return load_params(path)


def _stored(params: Params, key: str) -> object:
    value: object = params
    for part in key.split("."):
        value = getattr(value, part)
    return value


def test_the_walk_finds_the_floats_of_every_section():
    keys = dict(FIELDS)
    assert len(FIELDS) > 100
    assert keys["gndnet.training.gamma"] == "float" and keys["dslr.training.gamma_grid"] == "list"
    assert keys["data.ego.speed_range"] == "tuple" and "data.carla64.sensor.fov_up_deg" in keys
    assert {k.split(".")[0] for k in keys} >= {"data", "slam", "gndnet", "range_images", "dslr", "ae"}


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_every_float_refuses_nan_and_inf_naming_its_key(value):
    for key, kind in FIELDS:
        target = key if kind == "float" else f"{key}.0"
        with pytest.raises(ParamsError) as err:
            _load(key, kind, value)
        message = str(err.value)
        assert f"{target}: must be a finite number" in message and "\n" not in message, (key, message)


@BOUNDED
@given(st.sampled_from(FIELDS), st.floats(allow_nan=True, allow_infinity=True))
def test_any_value_of_any_float_loads_as_given_or_is_one_clear_line(field, value):
    key, kind = field
    try:
        params = _load(key, kind, value)
    except ParamsError as err:
        message = str(err)
        assert "\n" not in message and "p.yaml" in message
        if not math.isfinite(value):
            assert "must be a finite number" in message
        return
    assert math.isfinite(value)
    stored = _stored(params, key)
    assert stored == {"float": value, "tuple": (value, value), "list": [value]}[kind]
