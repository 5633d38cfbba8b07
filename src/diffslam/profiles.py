"""Profiles: named overlays of `params.yaml` that scale the whole pipeline (smoke, default, paper).

A profile file `profiles/<name>.yaml` holds a partial params mapping. Applying it first resets every key
that any profile sets to the default of the params models, then sets the profile's own values, in
`params.yaml` in place: mappings that are params sections merge key by key, every other value (numbers,
lists, dicts such as splits) is replaced whole. The file keeps its comments and the keys no profile names
(e.g. paths to real data). The result is validated before it is written, atomically.

So profiles exclude each other, and `default` (an empty overlay) restores the default pipeline after
`smoke` or `paper`, whatever the defaults are at the time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel

from diffslam.atomic import atomic_write
from diffslam.config.base import read_yaml, validate
from diffslam.config.defaults import round_trip_yaml, section_type, styled
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params

PROFILES_DIR = Path("profiles")


def profile_path(name: str, profiles_dir: str | Path = PROFILES_DIR) -> Path:
    """`profiles/<name>.yaml`, or `name` itself when it is a path to a YAML file."""
    if name.endswith((".yaml", ".yml")):
        return Path(name)
    return Path(profiles_dir) / f"{name}.yaml"


def available_profiles(profiles_dir: str | Path = PROFILES_DIR) -> list[str]:
    """The profile names found in `profiles_dir`."""
    return sorted(p.stem for p in Path(profiles_dir).glob("*.yaml"))


def load_profile(name: str, profiles_dir: str | Path = PROFILES_DIR) -> dict:
    """A profile's overlay mapping; `ParamsError` naming the file when it is missing or names unknown keys."""
    path = profile_path(name, profiles_dir)
    if not path.is_file():
        known = ", ".join(available_profiles(profiles_dir)) or "none"
        raise ParamsError(f"{path}: no such profile (known: {known})")
    overlay = read_yaml(path)
    _check_keys(Params, overlay, str(path), ())
    return overlay


def _section_field(model: type[BaseModel], key: str) -> type[BaseModel] | None:
    """The Section type of `model.key` when that field is itself a params section, else None."""
    return section_type(model.model_fields.get(key))


def _check_keys(model: type[BaseModel], overlay: dict, source: str, where: tuple[str, ...]) -> None:
    for key, value in overlay.items():
        if key not in model.model_fields:
            raise ParamsError(f"{source}: {'.'.join((*where, str(key)))}: unknown key")
        sub = _section_field(model, key)
        if sub is not None and isinstance(value, dict):
            _check_keys(sub, value, source, (*where, key))


def leaf_keys(overlay: dict, model: type[BaseModel] = Params, where: tuple[str, ...] = ()) -> dict[str, Any]:
    """Dotted key -> value of every value an overlay sets (a non-section value is one leaf, however nested)."""
    out: dict[str, Any] = {}
    for key, value in overlay.items():
        sub = _section_field(model, key)
        if sub is not None and isinstance(value, dict):
            out |= leaf_keys(value, sub, (*where, key))
        else:
            out[".".join((*where, key))] = value
    return out


def managed_defaults(profiles_dir: str | Path = PROFILES_DIR) -> dict:
    """The params models' defaults of every key that some profile in `profiles_dir` sets, as an overlay."""
    defaults = Params().model_dump(mode="json")
    keys: dict[str, None] = {}
    for name in available_profiles(profiles_dir):
        keys.update(dict.fromkeys(leaf_keys(load_profile(name, profiles_dir))))
    out: dict = {}
    for key in keys:
        *parents, leaf = key.split(".")
        node, value = out, defaults
        for part in parents:
            node, value = node.setdefault(part, {}), value[part]
        node[leaf] = value[leaf]
    return out


def _union(first: dict, second: dict, model: type[BaseModel] = Params) -> dict:
    """Overlay `second` on `first` (both plain overlays): sections merge, other values replace."""
    out = dict(first)
    for key, value in second.items():
        sub = _section_field(model, key)
        if sub is not None and isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _union(out[key], value, sub)
        else:
            out[key] = value
    return out


def effective_overlay(name: str, profiles_dir: str | Path = PROFILES_DIR) -> dict:
    """What applying profile `name` sets: the managed keys' defaults, then the profile's own values."""
    return _union(managed_defaults(profiles_dir), load_profile(name, profiles_dir))


def merge(base: dict, overlay: dict, current: dict, model: type[BaseModel] = Params) -> dict:
    """Set the overlay's values in `base` (in place; ruamel maps keep their comments); returns `base`.

    `current` holds the full validated values of `base`. A section the overlay enters but `base` does not
    spell out is first written whole from `current`: a partial mapping would otherwise take the class
    defaults of its other fields instead of the section's own defaults.
    """
    for key, value in overlay.items():
        sub = _section_field(model, key)
        if sub is not None and isinstance(value, dict):
            if not isinstance(base.get(key), dict):
                base[key] = styled(current[key])
            merge(base[key], value, current[key], sub)
        else:
            base[key] = styled(value)
    return base


def apply_profile(name: str, params_path: str | Path = "params.yaml",
                  profiles_dir: str | Path = PROFILES_DIR) -> Params:
    """Apply profile `name` to `params_path` in place and return the validated parameters."""
    overlay = effective_overlay(name, profiles_dir)
    params_path = Path(params_path)
    read_yaml(params_path)  # a clear error when the file is missing or not a mapping
    yaml = round_trip_yaml()
    document = yaml.load(params_path.read_text())
    current = validate(Params, _plain(document), str(params_path)).model_dump(mode="json")
    merge(document, overlay, current)
    params = validate(Params, _plain(document), f"{params_path} with profile '{name}'")
    atomic_write(params_path, lambda tmp: yaml.dump(document, tmp), in_place=True)
    return params


def _plain(value: Any) -> Any:
    """ruamel's commented containers -> plain dicts and lists (for validation)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value
