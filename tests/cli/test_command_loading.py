"""The command line imports only the module of the command it runs: a light command (the pipeline's headline
and report stages) starts without torch, whose import is most of a stage's start-up; and
`diffslam.cli.COMMANDS` names each command under the module that registers it."""

import json
import subprocess
import sys

import pytest

from diffslam.cli import COMMANDS


def _python(*args: str) -> subprocess.CompletedProcess:
    result = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-4000:]
    return result


LOADED = """
import sys
from diffslam.cli import main
sys.argv = ["diffslam", *sys.argv[1:]]
try:
    main()
finally:
    print(" ".join(sorted(sys.modules)), file=sys.stderr)
"""
"""Run `diffslam ARGS` through the console entry point, then name on stderr every module it imported."""


def test_a_light_command_starts_without_torch():
    result = _python("-c", LOADED, "headline", "--help")
    assert "--records" in result.stdout
    imported = set(result.stderr.split())
    assert "diffslam.cli.report_commands" in imported
    assert not {"torch", "diffslam.cli.experiment_commands"} & imported


REGISTERED = """
import importlib, json
from diffslam.cli import COMMANDS
from diffslam.cli.application import app
seen, found = set(), {}
for module in COMMANDS:
    importlib.import_module(f"diffslam.cli.{module}")
    names = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    found[module] = sorted(names - seen)
    seen |= names
print(json.dumps(found))
"""
"""Import the command modules one at a time; print, per module, the top-level names that it registered."""


@pytest.mark.slow  # a process that imports every command module
def test_each_command_is_listed_under_the_module_that_registers_it():
    found = json.loads(_python("-c", REGISTERED).stdout)
    assert found == {module: sorted(names) for module, names in COMMANDS.items()}
