"""Benchmark of the scale-out paths, each against its baseline measured in the same run.

1. Nearest-neighbour association of a real KITTI pair (voxel-downsampled): the torch route
   (`slam.torch_neighbours`, chunked cdist on the tensors' device) against scipy's cKDTree route (build +
   query, with the host round trip when the tensors are on CUDA). On CUDA the torch route's peak memory is
   printed beside its bound (one distance block of `MAX_BLOCK` elements).
2. Data-parallel training: the shared trainer on an MLP regression task, one process with global batch 2b
   against `torchrun --nproc_per_node 2` with batch b per process (gloo on CPU, nccl on 2+ GPUs): seconds per
   epoch and the largest weight difference between the two runs (they take the same steps).

Usage: .venv/bin/python benchmarks/bench_distributed.py [--data DIR] [--voxel 0.5] [--device cpu|cuda]
                                                        [--epochs 3] [--skip-ddp]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "kitti-velodyne-sample"
ITEMS, WIDTH = 4096, 256


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _timed(fn, device: torch.device, repeats: int = 3) -> float:
    """Best-of-`repeats` wall time of fn() in seconds (after one warm-up call)."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        _sync(device)
        tic = time.perf_counter()
        fn()
        _sync(device)
        best = min(best, time.perf_counter() - tic)
    return best


def bench_association(data: Path, voxel: float, device: torch.device) -> None:
    import open3d as o3d

    from diffslam.slam.association import NearestNeighbourIndex
    from diffslam.slam.torch_neighbours import MAX_BLOCK, TorchNearestNeighbourIndex

    files = sorted(data.glob("*.bin"))[:2]
    if len(files) < 2:
        print(f"association: skipped ({data} holds fewer than two KITTI scans)")
        return
    clouds = []
    for f in files:
        pts = np.fromfile(f, dtype=np.float32).reshape(-1, 4)[:, :3].astype(np.float64)
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)).voxel_down_sample(voxel)
        clouds.append(np.asarray(pcd.points, dtype=np.float32))
    n = min(len(c) for c in clouds)
    target = torch.from_numpy(clouds[0][:n])[None].to(device)
    query = torch.from_numpy(clouds[1][:n])[None].to(device)
    valid = torch.ones(1, n, dtype=torch.bool, device=device)

    def kd_tree():
        return NearestNeighbourIndex(target, valid, 1.0).associate(query)

    def torch_route():
        return TorchNearestNeighbourIndex(target, valid, 1.0).associate(query)

    t_kd, t_torch = _timed(kd_tree, device), _timed(torch_route, device)
    (i_kd, f_kd), (i_t, f_t) = kd_tree(), torch_route()
    agree = bool(torch.equal(f_kd, f_t) and torch.equal(i_kd[f_kd], i_t[f_t]))
    print(f"association, {n} x {n} points on {device}: cKDTree {t_kd * 1e3:.1f} ms, torch chunked "
          f"{t_torch * 1e3:.1f} ms, ratio torch/cKDTree {t_torch / t_kd:.2f}, same pairs: {agree}")
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
        base = torch.cuda.memory_allocated(device)
        torch_route()
        peak = torch.cuda.max_memory_allocated(device) - base
        print(f"association peak CUDA memory: {peak / 2**20:.1f} MiB (distance block bound "
              f"{MAX_BLOCK * 4 / 2**20:.0f} MiB)")


class RegressionTask:
    """y = sin(x W) for a fixed random W; MLP of width WIDTH; loss a mean over the batch's items."""

    def __init__(self, batch_size: int, device: torch.device):
        gen = torch.Generator().manual_seed(0)
        self.x = torch.randn(ITEMS, 32, generator=gen).to(device)
        self.y = torch.sin(self.x @ torch.randn(32, 8, generator=gen).to(device))
        self.model = nn.Sequential(nn.Linear(32, WIDTH), nn.ReLU(), nn.Linear(WIDTH, WIDTH), nn.ReLU(),
                                   nn.Linear(WIDTH, 8)).to(device)
        self.batch_size = batch_size

    def batches(self, slam, generator):
        return list(torch.randperm(ITEMS, generator=generator).split(self.batch_size))

    def losses(self, batch, slam):
        batch = batch.to(self.x.device)
        return {"model": ((self.model(self.x[batch]) - self.y[batch]) ** 2).mean()}


def train_run(out: Path, batch_size: int, epochs: int, device_name: str) -> None:
    """One training run (every rank of a torchrun launch runs this)."""
    from diffslam.config.runtime import RuntimeParams
    from diffslam.config.training import OptimiserParams, TrainingParams
    from diffslam.train import fit, resolve_device, seed_everything

    device = resolve_device(RuntimeParams(device=device_name))
    seed_everything(0)
    task = RegressionTask(batch_size, device)
    training = TrainingParams(epochs=epochs, warmup_epochs=0, batch_size=batch_size,
                              optimiser=OptimiserParams(lr=0.01, lr_step_epochs=10))
    fit(task, training, out, seed=0, use_slam=False, timings_path=Path(out) / "timings.csv",
        desc=f"bench b={batch_size}")


def bench_ddp(epochs: int, device: torch.device) -> None:
    import pandas as pd

    from diffslam.train import load_model_state

    if device.type == "cuda" and torch.cuda.device_count() < 2:
        print("data-parallel: skipped (needs 2 GPUs for nccl; run with --device cpu for gloo)")
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = {k: v for k, v in os.environ.items() if k not in ("RANK", "WORLD_SIZE", "LOCAL_RANK")}
        env.setdefault("OMP_NUM_THREADS", "1")
        base = [sys.executable, str(Path(__file__).resolve()), "--worker", "--epochs", str(epochs),
                "--device", device.type]
        tic = time.perf_counter()
        subprocess.run([*base, "--out", str(tmp / "one"), "--batch-size", "128"], env=env, check=True,
                       capture_output=True)
        wall_one = time.perf_counter() - tic
        tic = time.perf_counter()
        subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
                        *base[1:], "--out", str(tmp / "two"), "--batch-size", "64"], env=env, check=True,
                       capture_output=True)
        wall_two = time.perf_counter() - tic
        one = pd.read_csv(tmp / "one" / "curves.csv")
        two = pd.read_csv(tmp / "two" / "curves.csv")
        one_s = pd.read_csv(tmp / "one" / "timings.csv")["seconds"]  # the epochs' wall times: not in the curves
        two_s = pd.read_csv(tmp / "two" / "timings.csv")["seconds"]
        a, b = load_model_state(tmp / "one")[0], load_model_state(tmp / "two")[0]
        diff = max(float((a[k] - b[k]).abs().max()) for k in a)
    s1, s2 = one_s.median(), two_s.median()
    print(f"data-parallel on {device.type}, {int(one['batches'].iloc[0])} steps/epoch of global batch 128: "
          f"1 process {s1:.3f} s/epoch, 2 processes {s2:.3f} s/epoch, speed-up {s1 / s2:.2f}x; "
          f"wall incl. start-up {wall_one:.1f} s vs {wall_two:.1f} s; "
          f"final loss {one['loss_model'].iloc[-1]:.5f} vs {two['loss_model'].iloc[-1]:.5f}; "
          f"max weight difference {diff:.2e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--voxel", type=float, default=0.5)
    parser.add_argument("--device", choices=["cpu", "cuda"], default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--epochs", type=int, default=3)
    parser.add_argument("--skip-ddp", action="store_true")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--batch-size", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        train_run(args.out, args.batch_size, args.epochs, args.device)
        return
    device = torch.device(args.device)
    bench_association(args.data, args.voxel, device)
    if not args.skip_ddp:
        bench_ddp(args.epochs, device)


if __name__ == "__main__":
    main()
