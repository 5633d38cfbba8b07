"""`diffslam jobs`: the plan (how many commands at once, threads each), the run (logs, thread environment,
failures reported after every command has ended) and the command line's one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.config.runtime import RuntimeParams
from diffslam.train.jobs import JobError, JobPlan, log_name, plan_jobs, run_jobs


def _python(code: str) -> list[str]:
    return [sys.executable, "-c", code]


@pytest.mark.parametrize(("runtime", "commands", "cores", "accelerator", "expected"), [
    (RuntimeParams(), 2, 2, False, JobPlan(2, 1)),             # the two variants of a seed on this machine
    (RuntimeParams(), 3, 16, False, JobPlan(3, 1)),            # the CPU pin: one thread on every machine
    (RuntimeParams(), 2, 2, True, JobPlan(1, 1)),              # one GPU: one after the other, pinned threads
    (RuntimeParams(cpu_isa="native"), 3, 16, False, JobPlan(3, 5)),   # unpinned: the cores shared out
    (RuntimeParams(cpu_isa="native"), 3, 2, False, JobPlan(3, 1)),    # never fewer than one thread
    (RuntimeParams(cpu_isa="native"), 2, 2, True, JobPlan(1, None)),  # as alone: the default threads
    (RuntimeParams(nproc=2, cpu_isa="native"), 2, 8, False, JobPlan(1, None)),  # each launches torchrun itself
    (RuntimeParams(jobs=2, cpu_isa="native"), 5, 8, False, JobPlan(2, 4)),      # an integer caps the number
    (RuntimeParams(jobs=4, cpu_isa="native"), 2, 8, False, JobPlan(2, 4)),      # never more than the commands
    (RuntimeParams(threads=3), 2, 2, False, JobPlan(2, 3)),    # runtime.threads wins
])
def test_plan(runtime, commands, cores, accelerator, expected):
    assert plan_jobs(runtime, commands, cores=cores, accelerator=accelerator) == expected


def test_log_name_is_the_output_folder_when_there_is_one():
    assert log_name(["train", "ae", "--seed", "0", "--out", "models/ae/carla64/slam/seed0"]) == \
        "models_ae_carla64_slam_seed0.log"
    assert log_name(["check-params", "--out=a b/c"]) == "a_b_c.log"
    assert log_name(["check-params"]) == "check-params.log"


def test_commands_run_at_once_with_the_planned_threads_and_their_own_logs(tmp_path):
    code = ("import os, time; t = time.time(); time.sleep(1.0); "
            "print('threads', os.environ['OMP_NUM_THREADS'], round(t, 3)); print('bar 1\\rbar 2')")
    lines: list[str] = []
    logs = run_jobs([_python(code), _python(code)], JobPlan(2, 1), tmp_path / "logs",
                    titles=["one --out runs/a", "two --out runs/b"], echo=lines.append)
    assert [p.name for p in logs] == ["runs_a.log", "runs_b.log"]
    started = [float(p.read_text().split()[2]) for p in logs]  # each sleeps 1 s after it starts
    assert abs(started[0] - started[1]) < 0.9, "the second command waited for the first"
    for path in logs:
        text = path.read_bytes()
        assert text.startswith(b"threads 1 ") and b"bar 1\rbar 2" in text  # the log keeps every bar update
    relayed = [line for line in lines if line.startswith(("[1] threads", "[2] threads"))]
    assert len(relayed) == 2
    bars = sorted(line for line in lines if "bar" in line)
    assert bars == ["[1] bar 2", "[2] bar 2"], "a bar is relayed when it closes, not at every update"


def test_one_at_a_time_leaves_the_thread_environment_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    code = "import os; print(os.environ['OMP_NUM_THREADS'])"
    logs = run_jobs([_python(code)], JobPlan(1, None), tmp_path, echo=lambda line: None)
    assert logs[0].read_text().strip() == "7"


def test_a_failure_is_reported_after_the_others_have_finished(tmp_path):
    done = tmp_path / "done.txt"
    slow_ok = _python(f"import time, pathlib; time.sleep(0.8); pathlib.Path({str(done)!r}).write_text('ok')")
    fails = _python("import sys; print('boom'); sys.exit(3)")
    with pytest.raises(JobError) as err:
        run_jobs([fails, slow_ok], JobPlan(2, 1), tmp_path / "logs", titles=["bad --out x", "good --out y"],
                 echo=lambda line: None)
    message = str(err.value)
    assert "job 1 (`bad --out x`) exited with status 3" in message and "x.log" in message
    assert "good" not in message
    assert done.read_text() == "ok", "the command beside the failed one was not let finish"
    assert (tmp_path / "logs" / "x.log").read_text().strip() == "boom"


def test_cli_runs_diffslam_commands_and_fails_in_one_line(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"runtime": {"device": "cpu"}}))
    runner = CliRunner()
    ok = runner.invoke(app, ["jobs", "--params", str(params), "--logs", str(tmp_path / "logs"),
                             f"check-params {params}", f"diffslam check-params {params}"])
    assert ok.exit_code == 0, ok.output
    assert "2 command(s) done" in ok.output
    assert len(list((tmp_path / "logs").glob("*.log"))) == 2
    bad = runner.invoke(app, ["jobs", "--params", str(params), "--logs", str(tmp_path / "logs"), "check-params 'x"])
    assert bad.exit_code != 0 and "command 1" in str(bad.exception) and "quotation" in str(bad.exception)
    none = runner.invoke(app, ["jobs", "--params", str(params), "--logs", str(tmp_path / "logs"), "--", "-x"])
    assert none.exit_code != 0 and "names no diffslam command" in str(none.exception)


def test_a_bad_runtime_section_names_the_file_and_key(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"runtime": {"jobs": 0}}))
    result = CliRunner().invoke(app, ["jobs", "--params", str(params), "check-params"])
    assert result.exit_code != 0
    assert f"{params}: runtime" in str(result.exception) and "jobs" in str(result.exception)


def test_a_failed_diffslam_command_names_its_log(tmp_path):
    result = CliRunner().invoke(app, ["jobs", "--logs", str(tmp_path), "check-params --no-such-option"])
    assert result.exit_code != 0
    assert "exited with status 2" in str(result.exception)
    assert Path(tmp_path / "diffslam_check-params_--no-such-option.log").exists()


def test_for_repeats_a_command_for_every_value_of_a_params_list(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"runtime": {"device": "cpu"}, "dslr": {"seeds": [0, 2]}, "n": 3}))
    for seed in (0, 2):
        (tmp_path / f"p{seed}.yaml").write_text(yaml.safe_dump({"runtime": {"device": "cpu"}}))
    runner = CliRunner()
    ok = runner.invoke(app, ["jobs", "--params", str(params), "--logs", str(tmp_path / "logs"),
                             "--for", "seed=dslr.seeds", f"check-params {tmp_path}/p{{seed}}.yaml"])
    assert ok.exit_code == 0, ok.output
    assert "2 command(s) done" in ok.output
    logs = sorted((tmp_path / "logs").glob("*.log"))
    assert [p.name[-11:] for p in logs] == ["p0.yaml.log", "p2.yaml.log"]
    assert [p.read_text().split(":")[0][-7:] for p in logs] == ["p0.yaml", "p2.yaml"]
    for loop, problem in [("seed=dslr.nope", "has no key 'dslr.nope'"), ("seed=n", "'n' is not a non-empty list"),
                          ("seed", "expected NAME=KEY")]:
        bad = runner.invoke(app, ["jobs", "--params", str(params), "--for", loop, "check-params {seed}"])
        assert bad.exit_code != 0 and problem in str(bad.exception), (loop, bad.exception)


def test_the_jobs_command_starts_without_torch():
    """The parent of a stage's jobs only starts and watches them: it must not pay torch's import (2-4 s of CPU a
    stage), so the shared trainer's contract loads on first use."""
    code = "import sys, diffslam.cli.job_commands, diffslam.train.launch; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_every_name_of_the_trainer_contract_resolves():
    import diffslam.train

    for name in diffslam.train.__all__:
        assert getattr(diffslam.train, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        diffslam.train.nothing  # noqa: B018
