"""Cost of the CPU pin: pipeline stages timed under `runtime.cpu_isa: avx2` and `native`, in one run, and their ratio.

    python benchmarks/bench_cpu_pin.py [--params params.yaml] [--repeats 1] [--set KEY=VALUE ...] [--keep DIR]

Each variant gets its own folder holding a copy of `--params` with `runtime.cpu_isa` set (and the `--set`
overrides, dotted keys, YAML values), and runs the stages there as `python -m diffslam ...` (so through the
command line's entry, as DVC runs them), in an environment cleared of every switch the pin sets: `prepare`
(the benchmark under the folder, default profile unless overridden); `train_ae` (`diffslam jobs` training
AE_lidar's two variants of seed 0 at once, as the pipeline's stage does, on a short schedule: 6 epochs, SLAM
epochs 4 and 5, gamma 0.01); `gamma_ae` (`diffslam train ae-gamma` in one process, as its stage: the shared
warm-up, then a SLAM and a model-only epoch per gamma of the grid). Each variant trains on its own data. The
variants alternate (pinned first, then native, `--repeats` times) so that a drifting machine load weighs on
both. Prints each stage's wall-clock and CPU seconds (user + system of the stage and every process it started,
which other work on a shared machine disturbs less than the wall clock) per variant and their ratios pinned /
native (> 1: the pin costs time), and whether the two variants' data are the same bits (on a CPU above AVX2
they are not: that is what the pin is for).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from diffslam import cpu_pin

TRAIN_OVERRIDES = {"ae.training.epochs": 6, "ae.training.warmup_epochs": 3, "ae.training.slam_every": 1,
                   "ae.training.gamma": 0.01}


def _set(tree: dict, dotted: str, value: object) -> None:
    *parents, leaf = dotted.split(".")
    for key in parents:
        tree = tree.setdefault(key, {})
    tree[leaf] = value


def _stages(folder: Path) -> dict[str, list[str]]:
    run = folder / "runs"
    train = [f"train ae --variant {v} --seed 0 --out {run}/{v} --curves {run}/{v}.csv --gamma {run}/none.json"
             for v in ("baseline", "slam")]
    return {"prepare": ["prepare", "--params", "params.yaml", "--stats-out", "dataset.json"],
            "train_ae": ["jobs", *train],
            "gamma_ae": ["train", "ae-gamma", "--out", f"{run}/gamma.json"]}


def _tree_md5(root: Path) -> str:
    digest = hashlib.md5()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(hashlib.md5(path.read_bytes()).digest())
    return digest.hexdigest()[:12]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--stages", default="prepare,train_ae,gamma_ae",
                        help="comma-separated: prepare, train_ae, gamma_ae (each after prepare's data exist)")
    parser.add_argument("--keep", type=Path, default=None, help="work folder to keep (default: temporary)")
    args = parser.parse_args(argv)
    base = yaml.safe_load(args.params.read_text())
    for key, value in TRAIN_OVERRIDES.items():
        _set(base, key, value)
    for item in args.overrides:
        key, _, value = item.partition("=")
        _set(base, key, yaml.safe_load(value))
    env = {k: v for k, v in os.environ.items()
           if k not in {cpu_pin.MARKER, cpu_pin.THREADS_MARKER, *cpu_pin.THREAD_ENV, *cpu_pin.UNSET_ENV,
                        *(key for level in cpu_pin.LEVEL_ENV.values() for key in level)}}
    work = args.keep or Path(tempfile.mkdtemp(prefix="bench_cpu_pin_"))
    folders = {}
    for level in ("avx2", "native"):
        folder = (work / level).resolve()
        folder.mkdir(parents=True, exist_ok=True)
        params = yaml.safe_load(yaml.safe_dump(base))
        _set(params, "runtime.cpu_isa", level)
        _set(params, "data.root", str(folder / "data"))
        (folder / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
        folders[level] = folder
    times: dict[tuple[str, str], list[float]] = {}
    cpu: dict[tuple[str, str], list[float]] = {}
    stages = args.stages.split(",")
    for _ in range(args.repeats):
        for level, folder in folders.items():
            for stage in stages:
                command = [sys.executable, "-m", "diffslam", *_stages(folder)[stage]]
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                start = time.perf_counter()
                result = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True)
                seconds = time.perf_counter() - start
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                used = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
                if result.returncode != 0:
                    print(f"{stage} ({level}) failed:\n{result.stderr[-3000:]}", file=sys.stderr)
                    return 1
                times.setdefault((stage, level), []).append(seconds)
                cpu.setdefault((stage, level), []).append(used)
                print(f"{stage:9s} {level:6s} {seconds:8.1f} s wall, {used:8.1f} s CPU", flush=True)
    print(f"\n{'stage':9s} {'avx2 s':>8s} {'native s':>9s} {'ratio':>6s} | {'avx2 CPU s':>10s} {'native CPU s':>12s} "
          f"{'ratio':>6s}  (medians of {args.repeats}; ratio: avx2 / native)")
    for stage in stages:
        pinned, native = (statistics.median(times[(stage, level)]) for level in folders)
        pinned_cpu, native_cpu = (statistics.median(cpu[(stage, level)]) for level in folders)
        print(f"{stage:9s} {pinned:8.1f} {native:9.1f} {pinned / native:6.3f} | {pinned_cpu:10.1f} {native_cpu:12.1f} "
              f"{pinned_cpu / native_cpu:6.3f}")
    if "prepare" in stages:
        hashes = {level: _tree_md5(folder / "data") for level, folder in folders.items()}
        print(f"data md5: avx2 {hashes['avx2']}, native {hashes['native']}: "
              f"{'the same bits' if len(set(hashes.values())) == 1 else 'different bits'}")
    print(f"work folder: {work}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
