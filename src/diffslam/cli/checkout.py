"""Commands run the package of the checkout they run in.

The package is installed in editable mode, so `diffslam` imports the `src/` of the clone it was installed from.
DVC runs a queued or temporary-directory experiment (`dvc exp run --queue`, `--temp`) in a copy of the repository
at the queued commit; its stages called `diffslam`, which imported the workspace's `src/` instead: code edited in
the workspace after queueing produced the experiment's metrics while its commit and dvc.lock recorded the queued
code. `reexec_in_checkout` is the first thing `diffslam.cli.main` does: when the working folder is a diffslam
checkout (`pyproject.toml` and `src/diffslam/`) other than the one imported, the command is run again, the same
interpreter and arguments, with that checkout's `src/` first on `PYTHONPATH`. In the checkout the package was
installed from (every ordinary run, and every test, which sets `PYTHONPATH` itself) nothing happens.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

GUARD = "DIFFSLAM_CHECKOUT_SRC"
"""Set in the re-run command's environment: the checkout whose code it runs (never re-run twice)."""


def checkout_src(cwd: Path) -> Path | None:
    """`cwd/src` when `cwd` is a diffslam checkout, else None."""
    src = cwd / "src"
    if (cwd / "pyproject.toml").is_file() and (src / "diffslam" / "__init__.py").is_file():
        return src
    return None


def needs_reexec(cwd: Path, imported: Path, environ: dict) -> Path | None:
    """The `src/` to run instead of the imported package (`imported`: its folder), or None."""
    src = checkout_src(cwd)
    if src is None or GUARD in environ:
        return None
    if (src / "diffslam").resolve() == imported.resolve():
        return None
    return src


def reexec_in_checkout() -> None:
    """Replace this process by the same command run with the working folder's checkout code (see the module)."""
    import diffslam

    src = needs_reexec(Path.cwd(), Path(diffslam.__file__).parent, dict(os.environ))
    if src is None:
        return
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(src.resolve()), *filter(None, [env.get("PYTHONPATH")])])
    env[GUARD] = str(src.resolve())
    code = "import sys; sys.argv[0] = 'diffslam'; from diffslam.cli import main; main()"
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable, "-c", code, *sys.argv[1:]], env)
