"""The package's structure: no import circles (deferred, function-level imports included), the core (config,
models, slam, data, train, metrics, results, reports) and the core's part of the parameters (`params.py`) import
no experiment, so that an experiment package can be added or removed without touching the core (the experiments'
catalogue assembles `Params` above both), and nothing but the reports and the command line imports the
reports, so that a report-only edit re-runs no training or evaluation stage."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "diffslam"
CORE = ("config", "models", "slam", "data", "train", "metrics", "results", "reports", "params")
REPORT_USERS = ("reports", "cli")


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def _imports(path: Path, top_level_only: bool) -> set[str]:
    """diffslam modules imported by the file (`from X import y` counts as X.y when that is a module, else X)."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("diffslam")}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("diffslam"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if _is_module(sub) else node.module)
    return found


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def test_no_import_circles_even_through_deferred_imports():
    graph = {name: _imports(path, top_level_only=False) & MODULES.keys() for name, path in MODULES.items()}
    state: dict[str, int] = {}

    def visit(name: str, trail: list[str]) -> None:
        state[name] = 1
        for target in sorted(graph[name]):
            if state.get(target) == 1:
                cycle = trail[trail.index(target):] + [target] if target in trail else [name, target]
                raise AssertionError("import circle: " + " -> ".join(cycle))
            if target not in state:
                visit(target, [*trail, target])
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])


def test_the_core_imports_no_experiment():
    assert "diffslam.params" in MODULES and any(name.startswith("diffslam.train.") for name in MODULES)
    offenders = [f"{name} imports {target}" for name, path in MODULES.items()
                 if name.split(".")[1:2] and name.split(".")[1] in CORE
                 for target in _imports(path, top_level_only=False) if target.startswith("diffslam.experiments")]
    assert not offenders, offenders


def test_only_the_reports_and_the_command_line_import_the_reports():
    offenders = [f"{name} imports {target}" for name, path in MODULES.items()
                 if name.split(".")[1:2] and name.split(".")[1] not in REPORT_USERS
                 for target in _imports(path, top_level_only=False) if target.startswith("diffslam.reports")]
    assert not offenders, offenders


def test_each_experiment_config_imports_first_in_a_fresh_interpreter():
    """A package's `__init__` runs before its submodules, so a module that imports only when another came first
    hides a circle that the static graph above misses: an experiment's config importing itself back through
    `diffslam.config`'s `Params`."""
    import subprocess
    import sys

    names = sorted(n for n in MODULES if n.startswith("diffslam.experiments.") and n.endswith(".config"))
    assert len(names) >= 4, names
    failed = {}
    for name in names:
        result = subprocess.run([sys.executable, "-c", f"import {name}"], capture_output=True, text=True)
        if result.returncode:
            failed[name] = result.stderr.strip().splitlines()[-1]
    assert failed == {}
