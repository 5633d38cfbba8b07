"""The launcher: `diffslam train ...` re-executes itself under torchrun when runtime.nproc > 1."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.errors import ParamsError
from diffslam.train import environment, launch, precision


@pytest.fixture
def no_torchrun_env(monkeypatch):
    for key in environment.TORCHRUN_ENV:
        monkeypatch.delenv(key, raising=False)
    yield
    precision.configure(False)


@pytest.fixture
def captured_runs(monkeypatch):
    calls = []

    def fake_run(cmd, env, check):
        calls.append((cmd, env))
        return subprocess.CompletedProcess(cmd, 3)

    monkeypatch.setattr(launch.subprocess, "run", fake_run)
    return calls


def _params(tmp_path, **runtime):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"runtime": runtime}))
    return path


def test_params_path_is_read_from_the_command_line():
    assert str(launch.params_path(["train", "gndnet", "--params", "p.yaml"])) == "p.yaml"
    assert str(launch.params_path(["train", "ae", "--params=q.yaml", "--seed", "0"])) == "q.yaml"
    assert launch.params_path(["train", "ae"]) == launch.DEFAULT_PARAMS


def test_one_process_runs_in_place_with_the_runtime_settings(tmp_path, no_torchrun_env, captured_runs):
    path = _params(tmp_path, nproc=1, mixed_precision=True)
    assert launch.relaunch_under_torchrun(["train", "gndnet", "--params", str(path)]) is None
    assert precision.enabled_by_default() and captured_runs == []


def test_several_processes_relaunch_under_torchrun(tmp_path, no_torchrun_env, captured_runs):
    path = _params(tmp_path, device="cpu", nproc=2, threads=3)
    argv = ["train", "gndnet", "--variant", "slam", "--params", str(path)]
    assert launch.relaunch_under_torchrun(argv) == 3  # torchrun's exit status
    (cmd, env), = captured_runs
    assert cmd == [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
                   "--module", "diffslam", *argv]
    assert env["OMP_NUM_THREADS"] == "3"


def test_a_torchrun_child_does_not_relaunch(tmp_path, no_torchrun_env, captured_runs, monkeypatch):
    for key, value in zip(environment.TORCHRUN_ENV, ("1", "2", "1"), strict=True):
        monkeypatch.setenv(key, value)
    path = _params(tmp_path, device="cpu", nproc=2)
    assert launch.relaunch_under_torchrun(["train", "gndnet", "--params", str(path)]) is None
    assert captured_runs == []


def test_more_cuda_processes_than_gpus_is_a_params_error(tmp_path, no_torchrun_env, captured_runs):
    path = _params(tmp_path, device="cuda", nproc=64)
    with pytest.raises(ParamsError, match="runtime"):
        launch.relaunch_under_torchrun(["train", "gndnet", "--params", str(path)])
    assert captured_runs == []


def test_the_train_command_group_relaunches_and_passes_the_exit_status(tmp_path, no_torchrun_env, captured_runs,
                                                                       monkeypatch):
    path = _params(tmp_path, device="cpu", nproc=2)
    argv = ["train", "gndnet", "--variant", "slam", "--seed", "0", "--out", str(tmp_path / "run"),
            "--params", str(path)]
    monkeypatch.setattr(sys, "argv", ["diffslam", *argv])
    result = CliRunner().invoke(app, argv)
    assert result.exit_code == 3
    assert captured_runs[0][0][-len(argv):] == argv
    assert not (tmp_path / "run").exists()  # nothing trained in the launching process
