"""The published formats a set can be imported from (`data.<set>.source`), one module each in this folder.

A format registers itself where it is defined: its module decorates its sequence importer with
`@register_format("<name>")`. `available_formats()` imports every module of this folder (the way KISS-ICP's
`datasets` package finds its loaders), so a new format is one new file here and nothing else; `importer_of` is
what `diffslam.data.importers` and `prepare`'s up-front check look a source up by.

An importer reads sequence `name` under the folder `root` and organises it into range images of the set's
sensor `projection` (and ground elevation on `grid`, where the format has labels), at most `limit` frames
(None = all): `(root: Path, name: str, projection: SphericalProjection, grid: GridSpec, limit: int | None) ->
Sequence`.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from typing import TYPE_CHECKING

from diffslam.errors import ParamsError

if TYPE_CHECKING:
    from pathlib import Path

    from diffslam.data.benchmark import Sequence
    from diffslam.data.grid import GridSpec
    from diffslam.data.projection import SphericalProjection

    Importer = Callable[[Path, str, SphericalProjection, GridSpec, "int | None"], Sequence]

SYNTHETIC = "synthetic"
"""The source of a simulated set (`diffslam.data.sim`): no format to import."""
_FORMATS: dict[str, Callable] = {}


def register_format(name: str) -> Callable[[Importer], Importer]:
    """Decorator: register the decorated sequence importer as format `name` (a second format of the same name is
    an error)."""

    def add(importer: Importer) -> Importer:
        known = _FORMATS.get(name)
        if name == SYNTHETIC or (known is not None and known is not importer):
            raise ParamsError(f"data format '{name}' is already registered")
        _FORMATS[name] = importer
        return importer

    return add


def available_formats() -> dict[str, Importer]:
    """Format name -> its importer, for every module of this folder (imported here), by name."""
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")
    return dict(sorted(_FORMATS.items()))


def importer_of(source: str, key: str) -> Importer:
    """The importer of format `source`; a `ParamsError` naming the params key `key` and the known formats when
    there is none."""
    formats = available_formats()
    if source not in formats:
        raise ParamsError(f"{key}: unknown data source '{source}' (known: {', '.join([SYNTHETIC, *formats])})")
    return formats[source]
