"""A toy experiment added to a clone of the repository the way the README's "Adding a model" recipe says, so that
the smoke pipeline (`tests/pipeline/conftest.py`) runs its stages and the overview reports its table.

The toy's files lie in `tests/pipeline/toy_experiment/` at their paths in the repository: the new ones (its
package, its notebook) are copied; `dvc.yaml.add` holds its stages, merged into the clone's (`add_stages`); its
params.yaml section is written by `diffslam params defaults` from its schema; its line in the catalogue (with its
import) is written here. `add_toy` applies exactly the files the recipe names, and fails when the toy has a file
the recipe does not name or the recipe names one the toy does not have.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from ruamel.yaml import YAML

ROOT = Path(__file__).resolve().parents[2]
FILES = ROOT / "tests" / "pipeline" / "toy_experiment"
NAME = "toy"
"""The toy's name: its package, params section and commands (`diffslam train toy`, `diffslam evaluate toy`)."""
SECTION = "ToyParams"
"""Its params section's class (in its package's `__init__`)."""
TABLE = "tableZ_toy_mse"
"""Its table's stem (`diffslam.experiments.toy.tables`)."""
CATALOGUE = "src/diffslam/experiments/catalogue.py"
DECLARED = "src/diffslam/experiments/declared.py"
TABLES_DEP = re.compile(r"src/diffslam/experiments/\w+/tables\.py")


def recipe_files(readme: str, name: str = NAME) -> list[str]:
    """The files that the README's "Adding a model" section names for a model called `name` (the recipe's
    `mymodel`): each numbered step's backticked paths before its first ': ', and under the step that names the
    package folder, the module of each bullet; the folder itself stands for its `__init__.py` (once)."""
    if "\n## Adding a model\n" not in readme:
        raise AssertionError("README.md has no '## Adding a model' section")
    section = readme.split("\n## Adding a model\n", 1)[1].split("\n## ", 1)[0]
    files, package = [], None
    for line in section.splitlines():
        step = re.match(r"\d+\. (.*)", line)
        bullet = re.match(r"\s+- `([^`/]+)`:", line)
        if step:
            paths = re.findall(r"`([^`]+)`", step.group(1).split(": ", 1)[0])
            package = next((path for path in paths if path.endswith("/")), None)
            files += [f"{path}__init__.py" if path.endswith("/") else path for path in paths]
        elif bullet and package:
            files.append(package + bullet.group(1))
    return list(dict.fromkeys(path.replace("mymodel", name) for path in files))  # its `__init__.py` named twice


def _add_to_catalogue(repo: Path) -> None:
    """The toy's line in the catalogue's `CATALOGUE` (its package -> its params section), with its import."""
    path = repo / CATALOGUE
    text = path.read_text()
    imports = re.findall(r"^from diffslam\.experiments\.[\w.]+ import [^\n]+\n", text, re.M)
    assert imports, f"{CATALOGUE}: no `from diffslam.experiments.<name>... import <Section>` line"
    text = text.replace(imports[-1], f"{imports[-1]}from diffslam.experiments.{NAME} import {SECTION}\n")
    line = f'    "{NAME}": {{"{NAME}": {SECTION}}},\n'
    text, found = re.subn(r"^(CATALOGUE: [^\n]*= {\n(?:    [^\n]*\n)*)}", lambda m: m.group(1) + line + "}", text,
                          count=1, flags=re.M)
    assert found, f"{CATALOGUE}: no `CATALOGUE` mapping"
    path.write_text(text)


def _add_params_section(repo: Path) -> None:
    """The toy's params.yaml section, as `diffslam params defaults` writes it in the clone (its package and
    catalogue line already added): the whole file from the schemas, the rest of it unchanged."""
    env = {**os.environ, "PYTHONPATH": str(repo / "src")}
    result = subprocess.run([sys.executable, "-m", "diffslam", "params", "defaults", "--out", "params.yaml"], cwd=repo,
                            env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "\ntoy:" in (repo / "params.yaml").read_text(), "params.yaml: no toy section written"


def add_stages(dvc_yaml: dict, added: dict) -> None:
    """Merge `added` (`dvc.yaml.add`) into the stages of `dvc_yaml`: a new stage is added; an existing one gets
    the added matrix values and deps appended. Then every stage that depends on the tables' declarations
    (`experiments/declared.py`) depends on every experiment's `tables.py` that any of them depends on, the toy's
    included (`declared` imports them all)."""
    stages = dvc_yaml["stages"]
    for name, stage in added["stages"].items():
        if name not in stages:
            stages[name] = stage
            continue
        for key, values in stage.get("matrix", {}).items():
            stages[name]["matrix"][key] += [v for v in values if v not in stages[name]["matrix"][key]]
        stages[name]["deps"] += [dep for dep in stage.get("deps", []) if dep not in stages[name]["deps"]]
    readers = [stage for stage in stages.values() if DECLARED in stage.get("deps", [])]
    modules = list(dict.fromkeys([*(dep for stage in readers for dep in stage["deps"] if TABLES_DEP.fullmatch(dep)),
                                  f"src/diffslam/experiments/{NAME}/tables.py"]))
    for stage in readers:
        stage["deps"] += [module for module in modules if module not in stage["deps"]]


def _add_dvc_stages(repo: Path) -> None:
    """The toy's stages in the clone's dvc.yaml (`add_stages`), its comments kept."""
    yaml = YAML()
    yaml.width = 4096
    yaml.indent(mapping=2, sequence=4, offset=2)  # dvc.yaml's own layout
    dvc_yaml = yaml.load(repo / "dvc.yaml")
    add_stages(dvc_yaml, yaml.load(FILES / "dvc.yaml.add"))
    yaml.dump(dvc_yaml, repo / "dvc.yaml")


EDITS = {CATALOGUE: _add_to_catalogue, "params.yaml": _add_params_section, "dvc.yaml": _add_dvc_stages}
"""The files the toy adds to, and how."""


def toy_files() -> set[str]:
    """The files the toy writes, by their paths in the repository: its new files and those it adds to."""
    found = {str(path.relative_to(FILES)).removesuffix(".add") for path in FILES.rglob("*")
             if path.is_file() and "__pycache__" not in path.parts}
    return found | set(EDITS)


def add_toy(repo: Path, readme: Path = ROOT / "README.md") -> list[str]:
    """Add the toy experiment to the clone `repo` by the recipe of `readme`: exactly the files it names, each
    copied from the toy's files or added to (`EDITS`); those files."""
    named = recipe_files(readme.read_text())
    assert set(named) == toy_files(), (f"{readme.name}'s 'Adding a model' names {sorted(set(named) - toy_files())} "
                                       f"that the toy lacks, the toy has {sorted(toy_files() - set(named))} that it "
                                       f"does not name")
    for path in named:
        if path in EDITS:
            EDITS[path](repo)
        else:
            (repo / path).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(FILES / path, repo / path)
    return named
