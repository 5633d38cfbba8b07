"""The CPU pin: one instruction-set level and one thread count for every numeric library of a `diffslam` process.

Why: numpy, torch (its ATen kernels, oneDNN's convolutions, MKL's BLAS) and OpenBLAS choose their kernels by
the CPU they find at run time, and kernels of another width round differently in the last bits: numpy's AVX-512
`exp`/`log` and OpenBLAS's SkylakeX `dgemm` give other bits than their AVX2 kernels, so the synthetic benchmark,
and every model trained on it, came out different on an AVX2 machine. The thread count changes the order of
torch's parallel reductions the same way. Under the pin, every library runs at `runtime.cpu_isa` (AVX2,
x86-64-v3: every x86-64 CPU since 2013-2015 has it) with `runtime.threads` threads (1 unless set), on every
machine; `runtime.cpu_isa: native` turns the pin off (the machine's own kernels and threads: faster where the CPU
has more, the bits then depend on the CPU).

The libraries read their switches when they load, so the command line's entry (`diffslam.cli.main`) calls
`apply` before it imports any of them; child processes (`diffslam jobs`, torchrun, papermill's kernels) inherit
the environment. This module imports nothing heavy (the standard library, and PyYAML through
`diffslam.params_file`), and `dispatch_report` imports numpy and torch only when asked. Measurements:
docs/reproducibility.md.
"""

from __future__ import annotations

import ctypes
import glob
import os
import platform
import sys
from dataclasses import dataclass
from pathlib import Path

from diffslam.errors import ParamsError
from diffslam.params_file import read_yaml

CPU_LEVELS = ("avx2", "native")
"""Values of `runtime.cpu_isa`: a declared level, or `native` (no pin)."""
DEFAULT_LEVEL = "avx2"
DEFAULT_THREADS = 1
"""Threads per process under the pin when `runtime.threads` is null (the training jobs run one thread each on
this project's 2-core machine anyway)."""

MARKER = "DIFFSLAM_CPU_ISA"
"""Set by `apply` to the level a process runs at (`native` when unpinned), for its children and its reports."""
THREADS_MARKER = "DIFFSLAM_CPU_THREADS"

LEVEL_ENV = {
    "avx2": {
        "ATEN_CPU_CAPABILITY": "avx2",          # torch's ATen kernels (torch.backends.cpu.get_cpu_capability)
        "ONEDNN_MAX_CPU_ISA": "AVX2",           # oneDNN (torch's convolutions): jit:avx2 instead of avx512_core
        "DNNL_MAX_CPU_ISA": "AVX2",             # the same switch under oneDNN's older name
        "MKL_ENABLE_INSTRUCTIONS": "AVX2",      # MKL (torch's BLAS/LAPACK): no AVX-512 code path
        "MKL_CBWR": "AVX2",                     # MKL's conditional numerical reproducibility, AVX2 branch
        "NPY_ENABLE_CPU_FEATURES": "X86_V3",    # numpy 2.4's dispatch: the AVX2 group only, none above
        "OPENBLAS_CORETYPE": "Haswell",         # numpy's and scipy's OpenBLAS: the AVX2 kernels and blocking
        "NUMBA_CPU_NAME": "haswell",            # numba (the compiled ICP iterations): code for AVX2, not the host
    },
}
"""Each library's own switch for a level (docs/reproducibility.md: which ones the locked versions honour)."""

UNSET_ENV = ("NPY_DISABLE_CPU_FEATURES",)
"""Switches the pin removes: numpy refuses to start with both NPY_ENABLE_ and NPY_DISABLE_CPU_FEATURES set."""
THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")

LEVEL_FLAGS = {"avx2": ("avx", "avx2", "fma", "f16c", "bmi1", "bmi2", "movbe", "abm")}
"""The /proc/cpuinfo flags of a level (x86-64-v3; `abm` is LZCNT), as numpy's X86_V3 group requires them."""

HEAVY_MODULES = ("numpy", "torch", "scipy", "open3d", "pandas", "numba")
"""Libraries that read their switches when they load: once one is imported, the pin cannot reach it."""


@dataclass(frozen=True)
class Pin:
    """What a process runs at: `level` (one of CPU_LEVELS) and `threads` (None: the libraries' default)."""

    level: str
    threads: int | None

    @property
    def pinned(self) -> bool:
        return self.level != "native"

    def environment(self) -> dict[str, str]:
        """The environment variables that put a process under this pin (the markers included)."""
        env = {MARKER: self.level}
        if self.pinned:
            env.update(LEVEL_ENV[self.level])
        if self.threads is not None:
            env[THREADS_MARKER] = str(self.threads)
            env.update(dict.fromkeys(THREAD_ENV, str(self.threads)))
        return env


def resolve(level: str, threads: int | None) -> Pin:
    """The pin of `runtime.cpu_isa` `level` and `runtime.threads` `threads`: under a level, threads default to
    DEFAULT_THREADS (so that reductions run in the same order on every machine)."""
    if level not in CPU_LEVELS:
        raise ParamsError(f"runtime.cpu_isa: {level!r} is not one of {', '.join(CPU_LEVELS)}")
    if threads is None and level != "native":
        threads = DEFAULT_THREADS
    return Pin(level, threads)


def params_path(argv: list[str]) -> Path:
    """The parameter file a command line names (`--params F`, `--params=F`, `-p F` where F is no `key=value`
    papermill parameter), else `params.yaml` in the working directory."""
    for i, word in enumerate(argv):
        if word.startswith("--params="):
            return Path(word.split("=", 1)[1])
        if word in ("--params", "-p") and i + 1 < len(argv) and "=" not in argv[i + 1]:
            return Path(argv[i + 1])
    return Path("params.yaml")


def check_threads(value: object) -> object:
    """`runtime.threads` as given when it is null or a whole number >= 1 (`true` and `1.0` are neither);
    `ValueError` otherwise. The one rule of the key: the pin reads it here before the command validates the file
    (`diffslam.config.runtime`), and both must agree."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
        raise ValueError(f"{value!r} is not null or a whole number >= 1")
    return value


def read_pin(path: str | Path) -> Pin:
    """The pin `path`'s `runtime` section declares (the defaults where the file, the section or a key is
    missing or the file does not parse: the command reports a broken file itself, with its own message)."""
    path = Path(path)
    try:
        data = read_yaml(path) if path.is_file() else None
    except (OSError, ParamsError):
        data = None
    runtime = data.get("runtime") if isinstance(data, dict) else None
    runtime = runtime if isinstance(runtime, dict) else {}
    level = runtime.get("cpu_isa", DEFAULT_LEVEL)
    threads = runtime.get("threads")
    if not isinstance(level, str):
        raise ParamsError(f"{path}: runtime.cpu_isa: {level!r} is not one of {', '.join(CPU_LEVELS)}")
    try:
        check_threads(threads)
    except ValueError as err:
        raise ParamsError(f"{path}: runtime.threads: {err}") from None
    try:
        return resolve(level, threads)
    except ParamsError as err:
        raise ParamsError(f"{path}: {err}") from None


def cpu_flags() -> set[str] | None:
    """This CPU's feature flags (lower case, /proc/cpuinfo's names), or None where the OS does not say cheaply."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return None


def missing_flags(level: str, flags: set[str] | None) -> list[str]:
    """The flags of `level` that a CPU with `flags` lacks ([] where unknown or where the level is native)."""
    if level == "native" or flags is None:
        return []
    return [flag for flag in LEVEL_FLAGS[level] if flag not in flags]


def check_cpu(pin: Pin, machine: str | None = None, flags: set[str] | None = None) -> None:
    """Raise a one-line error naming the level when this CPU cannot run it (not x86-64, or lacking a flag)."""
    if not pin.pinned:
        return
    machine = (machine or platform.machine()).lower()
    switch = ("set runtime.cpu_isa: native in params.yaml to run at this CPU's own level "
              "(other bits than the committed run)")
    if machine not in ("x86_64", "amd64"):
        raise ParamsError(f"runtime.cpu_isa: {pin.level} needs an x86-64 CPU, this one is {machine}; {switch}")
    lacking = missing_flags(pin.level, cpu_flags() if flags is None else flags)
    if lacking:
        raise ParamsError(f"runtime.cpu_isa: {pin.level} needs a CPU with {', '.join(LEVEL_FLAGS[pin.level])}; "
                          f"this one lacks {', '.join(lacking)}; {switch}")


def apply(argv: list[str], environ: dict[str, str] | None = None) -> Pin:
    """Put this process (and its children) under the pin that the command line `argv`'s parameter file declares.

    Sets the environment only while none of HEAVY_MODULES is imported (a command-line process); a Python
    program that imported numpy or torch before calling the command line keeps the level it started with.
    Raises ParamsError (one line) for a bad `runtime.cpu_isa` / `runtime.threads` or a CPU below the level.
    """
    environ = os.environ if environ is None else environ
    pin = read_pin(params_path(argv))
    check_cpu(pin)
    if not any(name in sys.modules for name in HEAVY_MODULES):
        if pin.pinned:
            for key in UNSET_ENV:
                environ.pop(key, None)
        environ.update(pin.environment())
    return pin


def pinned_threads() -> int | None:
    """The thread count `apply` put this process under (None: unpinned, or not started by the command line), for
    libraries with no environment switch of their own (KISS-ICP's TBB reductions)."""
    value = os.environ.get(THREADS_MARKER, "")
    return int(value) if value.isdigit() and int(value) >= 1 else None


def _openblas_core() -> str | None:
    """The kernel family numpy's bundled OpenBLAS runs (e.g. Haswell, SkylakeX, Zen), None where not found."""
    import numpy

    libs = Path(numpy.__file__).parent.parent / "numpy.libs"
    for path in sorted(glob.glob(str(libs / "libscipy_openblas*.so*"))):
        lib = ctypes.CDLL(path)
        for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
            getter = getattr(lib, symbol, None)
            if getter is not None:
                getter.restype = ctypes.c_char_p
                return getter().decode()
    return None


def dispatch_report(with_torch: bool = True) -> dict[str, object]:
    """What this process actually runs at: the declared level and threads (from the environment `apply` set),
    numpy's highest dispatched SIMD group, numpy's OpenBLAS kernel family, and (`with_torch`) torch's ATen
    capability and intra-op threads and the CPU numba compiles for ("host": the machine's own). Imports numpy
    (and torch, numba): call it where they are loaded anyway."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    found = [group for group in __cpu_dispatch__ if __cpu_features__.get(group)]
    report: dict[str, object] = {
        "cpu_isa": os.environ.get(MARKER, "unset"),
        "threads": int(os.environ[THREADS_MARKER]) if THREADS_MARKER in os.environ else None,
        "numpy_simd": found[-1] if found else "baseline",
        "openblas_core": _openblas_core(),
    }
    if with_torch:
        import torch

        report["torch_capability"] = torch.backends.cpu.get_cpu_capability()
        report["torch_threads"] = torch.get_num_threads()
        import numba

        report["numba_cpu"] = numba.config.CPU_NAME or "host"
    return report


__all__ = ["CPU_LEVELS", "DEFAULT_LEVEL", "DEFAULT_THREADS", "LEVEL_ENV", "MARKER", "Pin", "apply", "check_cpu",
           "dispatch_report", "pinned_threads", "read_pin", "resolve"]
