"""Running the project's commands from tests: one subprocess, its output tail shown when it fails."""

from __future__ import annotations

import subprocess
from pathlib import Path


def run(args: list, cwd: Path, env: dict, timeout: float) -> subprocess.CompletedProcess:
    """`args` in `cwd` with `env`; an assertion error with the command's output tail when it fails."""
    result = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    command = " ".join(map(str, args))
    assert result.returncode == 0, f"{command} failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}"
    return result
