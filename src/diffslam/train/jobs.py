"""Several independent `diffslam` commands at once, the machine's cores shared between them (`diffslam jobs`).

Why: the models are small, and torch's intra-op threads scale poorly on them. On this project's 2-core
machine one AE_lidar training batch takes 53.5 ms with 2 threads and 58.2 ms with 1, while two 1-thread
processes side by side take 60 ms a batch each (three: 80-91 ms each). So a pipeline stage that trains
the baseline and the SLAM variant of a seed (or a dataset's seeds) as concurrent 1-thread processes does
the same work in about 0.55-0.6 of the time. Each process trains exactly as it would alone with that
many threads: the results depend on the seed and the thread count, not on what runs beside it.

How many at once (`runtime.jobs`): `auto` runs every command of the call together on CPU, each with the
CPU pin's threads (`runtime.threads`, 1 when null: the same reductions on every machine), or unpinned
(`runtime.cpu_isa: native`) `max(1, cores // commands)`; on CUDA, or with
`runtime.nproc > 1` (each command then launches torchrun itself), `auto` runs them one after the other.
An integer caps the number at once (memory: each holds its own data and model).

Each command's stdout and stderr go to its own log file, and are relayed prefixed with the job's number:
its log records at once, its progress bar every 30 s and when it closes (so two bars do not garble). A
failed command does not stop the others (their work is kept); the call then fails with one line naming the
command, its exit status and its log.
"""

from __future__ import annotations

import codecs
import os
import re
import shlex
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from diffslam.config.runtime import RuntimeParams
from diffslam.errors import DiffslamError
from diffslam.workers import usable_cores

PROGRESS_EVERY_S = 30.0
"""How often a running command's progress bar is echoed (its log holds every update)."""


class JobError(DiffslamError):
    """One or more of the commands `run_jobs` ran exited with a non-zero status."""


@dataclass(frozen=True)
class JobPlan:
    """How `run_jobs` runs its commands: at most `concurrent` at once, each with `threads` torch threads
    (None: the environment's, as the command would run alone)."""

    concurrent: int
    threads: int | None


def plan_jobs(runtime: RuntimeParams, commands: int, cores: int | None = None,
              accelerator: bool | None = None) -> JobPlan:
    """The plan for `commands` commands under `runtime` on `cores` CPU cores (default: this machine's)."""
    cores = usable_cores() if cores is None else cores
    if accelerator is None:
        from diffslam.train.device import resolve_device  # imports torch: only when the plan needs the device

        accelerator = resolve_device(runtime).type == "cuda"
    if runtime.jobs == "auto":
        concurrent = 1 if accelerator or runtime.nproc > 1 else commands
    else:
        concurrent = runtime.jobs
    concurrent = max(1, min(concurrent, commands))
    if concurrent == 1:  # one at a time: each command runs as it would alone
        return JobPlan(1, runtime.fixed_threads)
    return JobPlan(concurrent, runtime.fixed_threads or max(1, cores // concurrent))


def log_name(argv: list[str]) -> str:
    """A file name for the log of command `argv`: its `--out` value (else its words), '/' and odd
    characters replaced by '_', e.g. `models_ae_carla64_baseline_seed0.log`."""
    words = argv
    for i, word in enumerate(argv):
        if word == "--out" and i + 1 < len(argv):
            words = [argv[i + 1]]
        elif word.startswith("--out="):
            words = [word.split("=", 1)[1]]
    name = re.sub(r"[^A-Za-z0-9.-]+", "_", "_".join(words)).strip("_.")
    return f"{name[:120] or 'job'}.log"


class _Relay:
    """Echoes one child's output as it comes: each whole line (a log record) at once; a progress bar (text
    ended by a carriage return) at most every `every_s` seconds, and its last state when the bar closes."""

    def __init__(self, label: str, echo: Callable[[str], None], every_s: float = PROGRESS_EVERY_S):
        self.label, self.echo, self.every_s = label, echo, every_s
        self.current, self.bar, self.last = "", "", time.monotonic()

    def feed(self, text: str) -> None:
        for token in re.split(r"([\r\n])", text):
            if token == "\r":
                self.bar, self.current = self.current or self.bar, ""
                if self.bar and time.monotonic() - self.last >= self.every_s:
                    self._say(self.bar)
            elif token == "\n":
                if self.current:
                    self._say(self.current)
                self.current, self.bar = "", ""
            else:
                self.current += token

    def _say(self, line: str) -> None:
        self.echo(f"[{self.label}] {line.strip()}")
        self.last = time.monotonic()


def _copy_output(pipe, log_path: Path, relay: _Relay) -> None:
    """Copy a child's output into its log as it arrives, and through `relay`."""
    decoder = codecs.getincrementaldecoder("utf-8")(errors="replace")
    with open(log_path, "wb") as log:
        while chunk := pipe.read1(65536):
            log.write(chunk)
            log.flush()
            relay.feed(decoder.decode(chunk))
        relay.feed(decoder.decode(b"", final=True))


def run_jobs(commands: list[list[str]], plan: JobPlan, log_dir: Path, titles: list[str] | None = None,
             echo: Callable[[str], None] | None = None) -> list[Path]:
    """Run `commands` (full argv lists) under `plan`; each one's output in `log_dir/<log_name of its title>`.
    `titles` name the commands in messages and logs (default: the argv). Returns the log paths; raises
    `JobError` naming every failed command (after all have ended)."""
    echo = echo or (lambda line: print(line, file=sys.stderr, flush=True))
    titles = titles or [shlex.join(argv) for argv in commands]
    log_dir.mkdir(parents=True, exist_ok=True)
    logs = [log_dir / log_name(shlex.split(title)) for title in titles]
    if len(set(logs)) < len(logs):
        logs = [log_dir / f"{i + 1}_{path.name}" for i, path in enumerate(logs)]
    env = dict(os.environ)
    if plan.threads is not None:
        env.update(OMP_NUM_THREADS=str(plan.threads), MKL_NUM_THREADS=str(plan.threads))
    pending, running, failed = list(enumerate(commands)), [], []
    threads = "the default threads" if plan.threads is None else f"{plan.threads} thread(s) each"
    echo(f"jobs: {len(commands)} command(s), {plan.concurrent} at once, {threads}; logs in {log_dir}")
    try:
        while pending or running:
            while pending and len(running) < plan.concurrent:
                i, argv = pending.pop(0)
                echo(f"[{i + 1}] {titles[i]} (log {logs[i]})")
                child = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
                relay = threading.Thread(target=_copy_output, daemon=True,
                                         args=(child.stdout, logs[i], _Relay(str(i + 1), echo)))
                relay.start()
                running.append((i, child, relay))
            i, child, relay = _wait_any(running)
            running.remove((i, child, relay))
            relay.join()
            status = child.returncode
            echo(f"[{i + 1}] {'done' if status == 0 else f'failed (exit status {status})'}")
            if status != 0:
                failed.append((i, status))
    finally:
        for _, child, _ in running:  # interrupted: leave no orphan behind
            child.terminate()
    if failed:
        raise JobError("; ".join(f"job {i + 1} (`{titles[i]}`) exited with status {status}, log {logs[i]}"
                                 for i, status in failed))
    return logs


def _wait_any(running: list) -> tuple:
    """The first of the running (index, process, relay) entries to end (polled every 0.2 s)."""
    while True:
        for entry in running:
            if entry[1].poll() is not None:
                return entry
        try:
            running[0][1].wait(timeout=0.2)
        except subprocess.TimeoutExpired:
            pass
