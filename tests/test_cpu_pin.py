"""The CPU pin: with it, a `diffslam` process runs numpy, torch (ATen, oneDNN, MKL) and OpenBLAS at the declared
level and thread count, set by the command line's entry before any of them loads; without it (`cpu_isa:
native`), on a CPU that has more, they run at more. A CPU below the level, or a bad value, is a one-line error."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import yaml

from diffslam import cpu_pin
from diffslam.config.runtime import RuntimeParams
from diffslam.errors import ParamsError

PIN_KEYS = {cpu_pin.MARKER, cpu_pin.THREADS_MARKER, "NPY_DISABLE_CPU_FEATURES", *cpu_pin.THREAD_ENV,
            *(key for env in cpu_pin.LEVEL_ENV.values() for key in env)}

REPORT = """
import json, sys
from diffslam import cpu_pin
cpu_pin.apply(sys.argv[1:])
print(json.dumps(cpu_pin.dispatch_report()))
"""
"""Apply the pin of the command line's params file, then load the libraries and say what they run at."""

ENTRY = """
import json, sys
from diffslam import cpu_pin
from diffslam.cli import main
seen = []
apply = cpu_pin.apply
cpu_pin.apply = lambda argv: (seen.extend(m for m in cpu_pin.HEAVY_MODULES if m in sys.modules), apply(argv))[1]
sys.argv = ["diffslam", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
import torch
print(json.dumps({"loaded_before_pin": seen, "torch": torch.backends.cpu.get_cpu_capability(),
                  "threads": torch.get_num_threads()}))
"""
"""Run `diffslam ARGS` through the console entry point (a command whose module imports torch), recording which
libraries were loaded when the pin was applied; then say what torch runs at."""


def _clean_env() -> dict[str, str]:
    return {key: value for key, value in os.environ.items() if key not in PIN_KEYS}


def _python(code: str, *args: str, env: dict[str, str] | None = None, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=180,
                          env=_clean_env() if env is None else env, cwd=cwd)


def _params(tmp_path, **runtime) -> str:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"runtime": runtime}))
    return str(path)


def _report(tmp_path, **runtime) -> dict:
    result = _python(REPORT, "--params", _params(tmp_path, **runtime))
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout.splitlines()[-1])


@pytest.mark.slow  # a second Python process, started under the pin
def test_pinned_process_runs_every_library_at_the_declared_level(tmp_path):
    report = _report(tmp_path, cpu_isa="avx2")
    assert report["cpu_isa"] == "avx2" and report["threads"] == 1
    assert report["torch_capability"] == "AVX2"
    assert report["numpy_simd"] == "X86_V3"  # numpy's AVX2 dispatch group, none above it
    assert report["openblas_core"] in (None, "Haswell")
    assert report["torch_threads"] == 1
    assert report["numba_cpu"] == "haswell"


@pytest.mark.slow  # a second Python process, started under the pin
def test_declared_threads_reach_torch(tmp_path):
    report = _report(tmp_path, cpu_isa="avx2", threads=2)
    assert report["threads"] == 2 and report["torch_threads"] == 2


@pytest.mark.slow  # a second Python process, started under the pin
def test_without_the_pin_a_cpu_with_more_runs_at_more(tmp_path):
    flags = cpu_pin.cpu_flags() or set()
    if not {"avx512f", "avx512bw", "avx512vl", "avx512dq"} <= flags:
        pytest.skip("this CPU has no AVX-512: nothing above the declared level to fall back from")
    report = _report(tmp_path, cpu_isa="native")
    assert report["cpu_isa"] == "native" and report["threads"] is None
    assert report["torch_capability"].startswith("AVX512")
    assert report["numpy_simd"] not in ("X86_V3", "baseline")
    assert report["openblas_core"] != "Haswell"
    assert report["numba_cpu"] == "host"


@pytest.mark.slow  # a second Python process, started under the pin
def test_the_command_line_sets_the_pin_before_any_library_loads(tmp_path):
    params = _params(tmp_path, cpu_isa="avx2")
    result = _python(ENTRY, "register", "--help", "--params", params)  # slam_commands imports torch
    assert result.returncode == 0, result.stderr[-3000:]
    out = json.loads(result.stdout.splitlines()[-1])
    assert out == {"loaded_before_pin": [], "torch": "AVX2", "threads": 1}


@pytest.mark.slow  # a second Python process, started under the pin
def test_a_bad_level_is_a_one_line_error_naming_the_key(tmp_path):
    params = _params(tmp_path, cpu_isa="avx9")
    result = _python(ENTRY, "prepare", "--params", params)
    assert result.stderr.strip().splitlines() == [
        f"diffslam: error: {params}: runtime.cpu_isa: 'avx9' is not one of avx2, native"]
    with pytest.raises(ValueError, match="cpu_isa"):
        RuntimeParams(cpu_isa="avx9")


def test_a_cpu_below_the_level_gets_an_error_naming_the_level():
    pin = cpu_pin.resolve("avx2", None)
    with pytest.raises(ParamsError, match=r"runtime.cpu_isa: avx2 needs a CPU with .*; this one lacks avx2, fma"):
        cpu_pin.check_cpu(pin, machine="x86_64", flags={"avx", "f16c", "bmi1", "bmi2", "movbe", "abm"})
    with pytest.raises(ParamsError, match="avx2 needs an x86-64 CPU, this one is arm64; set runtime.cpu_isa: native"):
        cpu_pin.check_cpu(pin, machine="arm64")
    cpu_pin.check_cpu(cpu_pin.resolve("native", None), machine="arm64")  # unpinned: any CPU
    cpu_pin.check_cpu(pin, machine="x86_64", flags=set(cpu_pin.LEVEL_FLAGS["avx2"]))


def test_the_pin_reads_the_params_file_the_command_names(tmp_path):
    assert cpu_pin.params_path(["prepare", "--params", "a.yaml"]).name == "a.yaml"
    assert cpu_pin.params_path(["prepare", "--params=b.yaml"]).name == "b.yaml"
    assert cpu_pin.params_path(["report", "overview", "-p", "tables_dir=tables"]).name == "params.yaml"
    assert cpu_pin.read_pin(tmp_path / "missing.yaml") == cpu_pin.Pin("avx2", 1)  # the defaults
    assert cpu_pin.read_pin(_params(tmp_path, cpu_isa="native")) == cpu_pin.Pin("native", None)
    (tmp_path / "broken.yaml").write_text("runtime: [")
    assert cpu_pin.read_pin(tmp_path / "broken.yaml") == cpu_pin.Pin("avx2", 1)  # the command reports it
    with pytest.raises(ParamsError, match="runtime.threads: 0 is not null or a whole number >= 1"):
        cpu_pin.read_pin(_params(tmp_path, threads=0))


def test_the_pin_environment_holds_every_switch_and_unsets_numpy_s_opposite(tmp_path):
    env = {"NPY_DISABLE_CPU_FEATURES": "AVX512F", "OPENBLAS_CORETYPE": "SkylakeX"}
    pinned = cpu_pin.resolve("avx2", None).environment()
    assert pinned["ATEN_CPU_CAPABILITY"] == "avx2" and pinned["ONEDNN_MAX_CPU_ISA"] == "AVX2"
    assert pinned["MKL_ENABLE_INSTRUCTIONS"] == "AVX2" and pinned["NPY_ENABLE_CPU_FEATURES"] == "X86_V3"
    assert pinned["OMP_NUM_THREADS"] == "1" and pinned[cpu_pin.MARKER] == "avx2"
    assert cpu_pin.resolve("native", None).environment() == {cpu_pin.MARKER: "native"}
    code = ("import json, os; from diffslam import cpu_pin; env = dict(os.environ); cpu_pin.apply([], env); "
            "print(json.dumps(env))")
    result = _python(code, env={**_clean_env(), **env}, cwd=tmp_path)  # no params.yaml there: the default
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert "NPY_DISABLE_CPU_FEATURES" not in out and out["OPENBLAS_CORETYPE"] == "Haswell"  # the pin wins


def test_the_dataset_figures_record_the_level(monkeypatch):
    from diffslam.data.stats import runtime_figures

    monkeypatch.setenv(cpu_pin.MARKER, "avx2")
    monkeypatch.setenv(cpu_pin.THREADS_MARKER, "1")
    figures = runtime_figures()
    assert figures["cpu_isa"] == "avx2" and figures["threads"] == 1 and "torch_capability" not in figures
    assert isinstance(figures["numpy_simd"], str)


def test_kiss_icp_runs_on_the_pinned_threads(monkeypatch):
    from diffslam.experiments.dslr.config import KissIcpParams
    from diffslam.experiments.dslr.kiss_icp import kiss_config

    monkeypatch.setenv(cpu_pin.THREADS_MARKER, "1")
    assert cpu_pin.pinned_threads() == 1 and kiss_config(KissIcpParams()).registration.max_num_threads == 1
    monkeypatch.delenv(cpu_pin.THREADS_MARKER)
    assert cpu_pin.pinned_threads() is None and kiss_config(KissIcpParams()).registration.max_num_threads == 0


KERNEL = """
import json, sys
import nbformat, papermill
from diffslam import cpu_pin
cpu_pin.apply(sys.argv[1:])
nb = nbformat.v4.new_notebook()
nb.cells = [nbformat.v4.new_code_cell("import json\\nfrom diffslam import cpu_pin\\n"
                                      "print(json.dumps(cpu_pin.dispatch_report()))")]
nbformat.write(nb, sys.argv[-1] + "/in.ipynb")
papermill.execute_notebook(sys.argv[-1] + "/in.ipynb", sys.argv[-1] + "/out.ipynb", kernel_name="python3",
                           progress_bar=False)
print(nbformat.read(sys.argv[-1] + "/out.ipynb", as_version=4).cells[0].outputs[0]["text"])
"""
"""Apply the pin as `diffslam report` does (at its entry), then run a notebook with papermill: its kernel's view."""


@pytest.mark.slow  # a process that starts a notebook kernel
def test_a_report_notebook_s_kernel_runs_under_the_pin(tmp_path):
    result = _python(KERNEL, "--params", _params(tmp_path, cpu_isa="avx2"), str(tmp_path))
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report["cpu_isa"] == "avx2" and report["torch_capability"] == "AVX2" and report["numpy_simd"] == "X86_V3"
    assert report["torch_threads"] == 1
