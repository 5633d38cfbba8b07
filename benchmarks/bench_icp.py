"""Benchmark of the differentiable ICP against Open3D's point-to-plane ICP, measured in the same run.

On the real KITTI pairs (scan i+1 registered to scan i) voxel-downsampled to about 10,000 points:
1. time per pair: Open3D (normals + 10 iterations), ours forward, forward+backward (unroll, implicit);
   targets: forward <= 2x Open3D, forward+backward <= 5x Open3D;
2. autograd memory of unroll and implicit at 10 and 40 iterations (CUDA: peak allocated memory; CPU: bytes
   the graph saves for backward); target: implicit flat in the number of iterations;
3. the step gates `paper` and `accept`: distance to Open3D's converged solution after 3, 5, 10 iterations;
4. the training case: `slam_loss` on a window of 4 organised 40 x 256 scans (projective association).

Usage: .venv/bin/python benchmarks/bench_icp.py [--data DIR] [--voxel 0.5] [--repeats 3] [--device cpu|cuda]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np
import open3d as o3d
import torch

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.slam import icp, slam_loss
from diffslam.slam.association import organise

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "kitti-velodyne-sample"
REG = o3d.pipelines.registration


def load_scans(folder: Path) -> list[np.ndarray]:
    files = sorted(folder.glob("*.bin"))
    if len(files) < 2:
        raise SystemExit(f"{folder}: need at least two KITTI .bin scans")
    return [np.fromfile(f, dtype=np.float32).reshape(-1, 4)[:, :3].astype(np.float64) for f in files]


def downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    return np.asarray(cloud.voxel_down_sample(voxel).points)


def open3d_icp(src: np.ndarray, tgt: np.ndarray, iterations: int, max_distance: float) -> np.ndarray:
    """Open3D point-to-plane ICP including the target's normal estimation (20 neighbours, as ours)."""
    a = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
    b = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(tgt))
    b.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(20))
    return REG.registration_icp(a, b, max_distance, np.eye(4), REG.TransformationEstimationPointToPlane(),
                                REG.ICPConvergenceCriteria(1e-12, 1e-12, iterations)).transformation


def timed(fn, repeats: int) -> tuple[float, float]:
    """Median (wall, process CPU) time of fn() in milliseconds, after one warm-up call. CPU time is the
    robust figure on a shared machine, where other processes stretch wall time."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        wall.append((time.perf_counter() - start) * 1e3)
        cpu.append((time.process_time() - start_cpu) * 1e3)
    return statistics.median(wall), statistics.median(cpu)


def graph_bytes(fn, device: torch.device) -> int:
    """Memory the autograd graph of fn() holds: CUDA peak allocation, or on CPU the saved-tensor bytes."""
    if device.type == "cuda":
        torch.cuda.synchronize()
        torch.cuda.reset_peak_memory_stats()
        base = torch.cuda.memory_allocated()
        out = fn()
        torch.cuda.synchronize()
        peak = torch.cuda.max_memory_allocated() - base
        del out
        return peak
    seen: dict[int, int] = {}

    def pack(t):
        seen[id(t)] = t.numel() * t.element_size()
        return t

    with torch.autograd.graph.saved_tensors_hooks(pack, lambda t: t):
        out = fn()
    del out
    return sum(seen.values())


def time_pair(src: np.ndarray, tgt: np.ndarray, s: torch.Tensor, t: torch.Tensor, base: IcpParams, repeats: int,
              device: torch.device) -> dict[str, tuple[float, float]]:
    """Milliseconds per pair of Open3D and of our forward and forward+backward passes."""
    out = {"open3d": timed(lambda: open3d_icp(src, tgt, base.iterations, base.max_distance), repeats)}
    with torch.no_grad():
        out["ours forward"] = timed(lambda: icp(s, t, config=base), repeats)
    for mode in ("unroll", "implicit"):
        params = base.model_copy(update={"backward": mode})

        def fwd_bwd(params=params):
            w = torch.ones(s.shape[:-1], device=device, requires_grad=True)
            icp(s, t, w, config=params).transform.sum().backward()

        out[f"ours fwd+bwd {mode}"] = timed(fwd_bwd, repeats)
    return out


def pose_error(T: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    E = np.linalg.inv(ref) @ T
    return float(np.linalg.norm(E[:3, 3])), math.degrees(math.acos(np.clip((np.trace(E[:3, :3]) - 1) / 2, -1, 1)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--voxel", type=float, default=0.5)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = parser.parse_args()
    device = torch.device(args.device)
    raw = load_scans(args.data)
    scans = [downsample(p, args.voxel) for p in raw]
    pairs = [(scans[i + 1], scans[i]) for i in range(len(scans) - 1)]
    print(f"{len(pairs)} KITTI pairs, voxel {args.voxel} m: {np.mean([len(s) for s, _ in pairs]):.0f} points a scan; "
          f"{args.iterations} iterations; device {device}; torch threads {torch.get_num_threads()}")
    base = IcpParams(iterations=args.iterations)

    def tensors(src, tgt):
        return (torch.from_numpy(src).float().to(device)[None], torch.from_numpy(tgt).float().to(device)[None])

    # 1. time per pair
    rows: dict[str, list[tuple[float, float]]] = {}
    for src, tgt in pairs:
        for name, ms in time_pair(src, tgt, *tensors(src, tgt), base, args.repeats, device).items():
            rows.setdefault(name, []).append(ms)
    o3d_wall, o3d_cpu = np.mean(rows["open3d"], axis=0)
    print("\n| method | wall ms per pair | x Open3D (wall) | CPU ms per pair | x Open3D (CPU) | target |")
    print("|---|---|---|---|---|---|")
    targets = {"open3d": "", "ours forward": "<= 2", "ours fwd+bwd unroll": "<= 5", "ours fwd+bwd implicit": "<= 5"}
    for name, values in rows.items():
        wall, cpu = np.mean(values, axis=0)
        print(f"| {name} | {wall:.1f} | {wall / o3d_wall:.2f} | {cpu:.1f} | {cpu / o3d_cpu:.2f} | {targets[name]} |")

    # 2. autograd memory
    s, t = tensors(*pairs[0])
    print("\n| backward | iterations | graph memory MiB |")
    print("|---|---|---|")
    for mode in ("unroll", "implicit"):
        for iterations in (10, 40):
            params = base.model_copy(update={"backward": mode, "iterations": iterations})
            w = torch.ones(s.shape[:-1], device=device, requires_grad=True)
            mib = graph_bytes(lambda params=params, w=w: icp(s, t, w, config=params).transform, device) / 2**20
            print(f"| {mode} | {iterations} | {mib:.1f} |")

    # 3. step gates: distance to Open3D's converged solution
    converged = [open3d_icp(src, tgt, 100, base.max_distance) for src, tgt in pairs]
    print("\n| gate | step_sharpness | iterations | trans error cm | rot error deg | final residual cm^2 |")
    print("|---|---|---|---|---|---|")
    for gate, sharpness in (("paper", 1.0), ("accept", 1.0), ("accept", 100.0), ("accept", 1e4)):
        for iterations in (3, 5, 10):
            params = base.model_copy(update={"gate": gate, "step_sharpness": sharpness, "iterations": iterations})
            errs, resid = [], []
            for (src, tgt), ref in zip(pairs, converged, strict=True):
                with torch.no_grad():
                    result = icp(*tensors(src, tgt), config=params)
                errs.append(pose_error(result.transform[0].double().cpu().numpy(), ref))
                resid.append(float(result.error[0]) * 1e4)
            dt, dr = np.mean(errs, axis=0)
            print(f"| {gate} | {sharpness:g} | {iterations} | {dt * 100:.2f} | {dr:.3f} | {np.mean(resid):.2f} |")

    # 4. the training case: slam_loss on organised 40 x 256 windows
    kitti64 = SphericalProjection.uniform(64, 2.0, -24.8, 512)
    crop = SphericalProjection(kitti64.elevation_deg[5:45], 256)
    window = torch.stack([organise(torch.from_numpy(p).float(), kitti64)[5:45, ::2] for p in raw[:4]])[None]
    window = window.to(device)
    print(f"\nslam_loss on a window of 4 organised 40 x 256 scans ({int((window.abs().sum(-1) > 0).sum())} returns)")
    print("| backward | forward wall ms | forward CPU ms | forward+backward wall ms | forward+backward CPU ms |")
    print("|---|---|---|---|---|")
    noise = 0.02 * torch.randn(window.shape, generator=torch.Generator().manual_seed(0)).to(device)
    for mode in ("unroll", "implicit"):
        config = SlamParams(icp=base.model_copy(update={"backward": mode}))
        with torch.no_grad():
            fwd = timed(lambda config=config: slam_loss(window + noise, window, config=config, projection=crop),
                        args.repeats)

        def train_step(config=config):
            pred = (window + noise).requires_grad_(True)
            slam_loss(pred, window, config=config, projection=crop).backward()

        both = timed(train_step, args.repeats)
        print(f"| {mode} | {fwd[0]:.0f} | {fwd[1]:.0f} | {both[0]:.0f} | {both[1]:.0f} |")


if __name__ == "__main__":
    main()
