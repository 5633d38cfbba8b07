"""Every experiment's tables and checklist targets, declared in `diffslam.results.tables` and
`diffslam.results.targets` on import: those of each catalogue entry whose package has a `tables` module
(`<experiment>/tables.py`: `TABLES`, in the README block's order, and `TARGETS`), in the catalogue's order.

The reports, the README's results block and the headline step import this module and know an experiment by its
declarations alone. A stage that imports it depends on every `tables.py` (dvc.yaml lists them), and on nothing
else of the experiments: it imports no command, model or pipeline.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from diffslam.experiments.catalogue import CATALOGUE
from diffslam.results.tables import TableSpec, declare
from diffslam.results.targets import SECTIONS, TargetSpec, declare_targets


def tables_modules() -> dict[str, ModuleType]:
    """Experiment -> its `tables` module, for every catalogue entry that has one."""
    names = [name for name in CATALOGUE if importlib.util.find_spec(f"diffslam.experiments.{name}.tables")]
    return {name: importlib.import_module(f"diffslam.experiments.{name}.tables") for name in names}


def _checklist(modules: list[ModuleType]) -> list[TargetSpec]:
    """Every experiment's targets in the checklist's order: by group (`diffslam.results.targets.SECTIONS`), each
    group's required targets before its aims, and within those in the catalogue's order."""
    targets = [spec for module in modules for spec in module.TARGETS]
    return [spec for section in SECTIONS for required in (True, False) for spec in targets
            if spec.section == section and spec.required == required]


_MODULES = list(tables_modules().values())
TABLES: tuple[TableSpec, ...] = declare(*(spec for module in _MODULES for spec in module.TABLES))
TARGETS: tuple[TargetSpec, ...] = declare_targets(*_checklist(_MODULES))
