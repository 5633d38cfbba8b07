"""`diffslam train ...` on several processes: re-execute the command under torchrun when params ask for it.

Every `diffslam train <model> ...` first runs `prepare_training` (the `train` command group's callback):
it reads the `runtime` section of the command's `--params` file, applies the per-process settings
(threads, mixed precision) and, when `runtime.nproc > 1` and the process was not started by torchrun,
runs the same command line as

    python -m torch.distributed.run --standalone --nproc_per_node <nproc> --module diffslam train <model> ...

and exits with its status. The torchrun children see torchrun's environment (RANK, WORLD_SIZE,
LOCAL_RANK) and train as ranks of one run (`diffslam.train.distributed`). A `dvc repro` stage that calls
`diffslam train ...` therefore launches torchrun whenever `params.yaml` says `runtime.nproc: N`.
For several machines, start torchrun (or SLURM's srun) yourself on every node: the command then runs
as a rank and does not re-launch (README, "Scaling out"; docs/training.md).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from diffslam.config.base import DEFAULT_PARAMS, read_yaml, validate
from diffslam.config.runtime import RuntimeParams
from diffslam.errors import ParamsError
from diffslam.train.environment import under_torchrun

# torch and the trainer are imported inside the functions: every `diffslam` command loads this module
# (through the CLI) and most never train.

def load_runtime(path: Path) -> RuntimeParams:
    """The `runtime` section of a parameter file (only that section is validated: launching needs no more)."""
    return validate(RuntimeParams, read_yaml(path).get("runtime") or {}, f"{path}: runtime")


def params_path(argv: list[str]) -> Path:
    """The value of `--params` (as `--params FILE` or `--params=FILE`) in a command line, else the default."""
    for i, arg in enumerate(argv):
        if arg == "--params" and i + 1 < len(argv):
            return Path(argv[i + 1])
        if arg.startswith("--params="):
            return Path(arg.split("=", 1)[1])
    return DEFAULT_PARAMS


def torchrun_command(argv: list[str], nproc: int) -> list[str]:
    """The torchrun command line that runs `diffslam <argv>` as `nproc` processes on this machine."""
    return [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={nproc}",
            "--module", "diffslam", *argv]


def apply_runtime(runtime: RuntimeParams) -> None:
    """Per-process settings: torch threads and the mixed-precision default of the trainer."""
    import torch

    from diffslam.train import precision

    if runtime.threads is not None:
        torch.set_num_threads(runtime.threads)
    precision.configure(runtime.mixed_precision)


def check_processes(runtime: RuntimeParams) -> None:
    """`ParamsError` when more CUDA processes are asked for than there are visible GPUs."""
    import torch

    from diffslam.train.device import resolve_device

    if resolve_device(runtime).type == "cuda" and runtime.nproc > torch.cuda.device_count():
        raise ParamsError(f"runtime.nproc: {runtime.nproc} processes asked for but only "
                          f"{torch.cuda.device_count()} GPU(s) are visible")


def relaunch_under_torchrun(argv: list[str]) -> int | None:
    """Apply the runtime params of `diffslam <argv>`; run it under torchrun if they ask for several
    processes (and this is not already a torchrun child). Returns torchrun's exit status, or None when
    the command should go on in this process."""
    if "--help" in argv:
        return None
    runtime = load_runtime(params_path(argv))
    apply_runtime(runtime)
    if runtime.nproc == 1 or under_torchrun():
        return None
    check_processes(runtime)
    env = dict(os.environ)
    if runtime.threads is not None:
        env["OMP_NUM_THREADS"] = str(runtime.threads)
    cmd = torchrun_command(argv, runtime.nproc)
    print(f"diffslam: runtime.nproc = {runtime.nproc}: running {' '.join(cmd)}", file=sys.stderr, flush=True)
    return subprocess.run(cmd, env=env, check=False).returncode


def prepare_training() -> None:
    """Callback of the `diffslam train` command group (see the module docstring)."""
    import typer

    status = relaunch_under_torchrun(sys.argv[1:])
    if status is not None:
        raise typer.Exit(status)
