"""Benchmark of the differentiable ICP against Open3D's point-to-plane ICP, measured in the same run.

On the real KITTI pairs (scan i+1 registered to scan i) voxel-downsampled to about 10,000 points:
1. time per pair, every method in turns: Open3D (normals + 10 iterations); the 'compiled' solver's (Open3D's) forward,
   forward+backward to weights and source points, and with target points (targets: <= 1.1, 1.5, 2 x Open3D);
   the 'torch' solver's forward, forward+backward (implicit, unroll);
2. autograd memory of unroll and implicit at 10 and 40 iterations (CUDA: peak allocated memory; CPU: bytes
   the graph saves for backward); target: implicit flat in the number of iterations;
3. the 'compiled' solver (Open3D) and the soft LM's step gates `paper` and `accept`: distance to Open3D's converged
   solution after 3, 5, 10 iterations;
4. the training case: one SLAM batch of the profile's (`--params`) own windows (GndNet's strided kitti scans
   with soft non-ground weights; AE/DSLR's carla64 crops), on simulated scans: `slam_loss` against a cached
   reference as training runs it, forward and forward+backward time (and the ratio to the first choice:
   the profile's association with difference normals, unroll) and autograd memory, per association and
   normals, unroll / implicit and 1, 2, 4 x `--iterations` (memory only for 2 and 4 x), and the
   'compiled' solver (the default association: the soft LM's kernel; nearest association: Open3D).

Usage: .venv/bin/python benchmarks/bench_icp.py [--data DIR] [--voxel 0.5] [--repeats 15] [--threads 1]
       [--device cpu|cuda]
       [--params params.yaml] [--windows-only]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from pathlib import Path

import numpy as np
import open3d as o3d
import torch

from diffslam.config import DEFAULT_PARAMS
from diffslam.config.slam import IcpParams, SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.data.sim.world import simulate_sequence
from diffslam.experiments.catalogue import load_params
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.slam import icp, odometry, slam_loss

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
    return interleaved({"fn": fn}, repeats)["fn"]


def interleaved(fns: dict, repeats: int) -> dict[str, tuple[float, float]]:
    """Median (wall, process CPU) milliseconds of each of `fns`, timed in turns (one call of each per round,
    `repeats` rounds, after a warm-up round), so that a change of the machine's load hits all alike."""
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for round_ in range(repeats + 1):
        for name, fn in fns.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            fn()
            if torch.cuda.is_available():
                torch.cuda.synchronize()
            if round_:
                wall[name].append((time.perf_counter() - start) * 1e3)
                cpu[name].append((time.process_time() - start_cpu) * 1e3)
    return {name: (statistics.median(wall[name]), statistics.median(cpu[name])) for name in fns}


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


TARGETS = {"open3d": "", "compiled solver (Open3D): forward": "<= 1.1",
           "compiled solver (Open3D): fwd+bwd, weights + source points": "<= 1.5",
           "compiled solver (Open3D): fwd+bwd, + target points": "<= 2",
           "torch solver: forward": "", "torch solver: fwd+bwd implicit": "", "torch solver: fwd+bwd unroll": ""}


def time_pair(src: np.ndarray, tgt: np.ndarray, s: torch.Tensor, t: torch.Tensor, base: IcpParams, repeats: int,
              device: torch.device) -> dict[str, tuple[float, float]]:
    """Milliseconds per pair of Open3D and of both solvers' forward and forward+backward passes, in turns."""
    lib, soft = base.model_copy(update={"solver": "compiled"}), base.model_copy(update={"solver": "torch"})

    def forward(params):
        with torch.no_grad():
            icp(s, t, config=params)

    def fwd_bwd(params, target_grad=False):
        w = torch.ones(s.shape[:-1], device=device, requires_grad=True)
        src = s.clone().requires_grad_(True)
        tgt = t.clone().requires_grad_(target_grad)
        icp(src, tgt, w, config=params).transform.sum().backward()

    return interleaved({
        "open3d": lambda: open3d_icp(src, tgt, base.iterations, base.max_distance),
        "compiled solver (Open3D): forward": lambda: forward(lib),
        "compiled solver (Open3D): fwd+bwd, weights + source points": lambda: fwd_bwd(lib),
        "compiled solver (Open3D): fwd+bwd, + target points": lambda: fwd_bwd(lib, True),
        "torch solver: forward": lambda: forward(soft),
        "torch solver: fwd+bwd implicit": lambda: fwd_bwd(soft),
        "torch solver: fwd+bwd unroll": lambda: fwd_bwd(soft.model_copy(update={"backward": "unroll"})),
    }, repeats)


def pose_error(T: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    E = np.linalg.inv(ref) @ T
    return float(np.linalg.norm(E[:3, 3])), math.degrees(math.acos(np.clip((np.trace(E[:3, :3]) - 1) / 2, -1, 1)))


def profile_windows(params_path: Path) -> dict[str, tuple[torch.Tensor, torch.Tensor, SphericalProjection, IcpParams]]:
    """The SLAM windows that the default profile's training feeds to `slam_loss`, on simulated scans:
    name -> (points (B, T, h, w, 3), weights (B, T, h, w), projection, the task's resolved ICP parameters:
    `slam.icp` with GndNet's `gndnet.slam` association and pixel window, or AE/DSLR's `range_images.slam`
    association and pairs, as their tasks resolve them).

    GndNet: `gndnet.slam.windows_per_batch` windows of `gndnet.slam.window` scans of the kitti sensor at
    every `row_stride`-th beam and `col_stride`-th column, with soft non-ground weights (z above the
    sensor-height ground plane); AE/DSLR: `range_images.slam.slam_windows_per_batch` windows of
    `range_images.slam.window` scans of the carla64 crop (rows 5:45, every 2nd column)."""
    params = load_params(params_path)
    out = {}
    g = params.gndnet.slam
    sensor = params.data.set_params(params.gndnet.dataset).sensor
    full = SphericalProjection.uniform(sensor.beams, sensor.fov_up_deg, sensor.fov_down_deg, sensor.width)
    seq = simulate_sequence(params.data, sensor, g.window * g.windows_per_batch, np.random.default_rng(0))
    width = sensor.width // g.col_stride
    pts = torch.from_numpy(seq.dynamic[:, :: g.row_stride, g.col_stride // 2 :: g.col_stride, :3][:, :, :width])
    pts = pts.reshape(g.windows_per_batch, g.window, *pts.shape[1:]).float()
    sel = params.gndnet.selection
    weights = torch.sigmoid((pts[..., 2] + sensor.height - sel.tau) / sel.temperature) * (pts.abs().sum(-1) > 0)
    out["gndnet"] = (pts, weights, SphericalProjection(full.elevation_deg[:: g.row_stride], width),
                     branch_slam_params(params.slam, g).icp)
    a = params.range_images.slam
    sensor = params.data.set_params(params.ae.dataset).sensor
    full = SphericalProjection.uniform(sensor.beams, sensor.fov_up_deg, sensor.fov_down_deg, sensor.width)
    crop = params.range_images.preprocess.crop[params.ae.dataset]
    windows = a.slam_windows_per_batch or a.windows_per_batch
    seq = simulate_sequence(params.data, sensor, a.window * windows, np.random.default_rng(1))
    pts = torch.from_numpy(seq.static[:, crop.row_start:crop.row_stop, :: crop.column_step, :3]).float()
    pts = pts[:, :: a.pixel_stride, :: a.pixel_stride].reshape(windows, a.window, *pts.shape[1:])
    proj = SphericalProjection(full.elevation_deg[crop.row_start:crop.row_stop:a.pixel_stride],
                               pts.shape[3])
    out["ae / dslr"] = (pts, (pts.abs().sum(-1) > 0).float(), proj, branch_slam_params(params.slam, a).icp)
    return out


def slam_window_figures(params_path: Path, iterations: int, repeats: int, device: torch.device,
                        memory_scales: tuple[int, ...] = (2, 4)) -> None:
    """Time and autograd memory of one SLAM batch as training runs it (`slam_loss` against a cached
    reference, gradient to the predicted points and weights), per association, backward and iterations
    (timed at `iterations`; the graph's memory also at each of `memory_scales` x `iterations`)."""
    print(f"\nSLAM batches of the profile {params_path} (simulated scans; before: the SLAM branch's first choice, "
          "slam.icp's association with difference normals, sequential pairs)")
    before = load_params(params_path).slam.icp.association
    print("| task | points | association | backward | iterations | forward CPU ms | fwd+bwd CPU ms | "
          "x before unroll fwd+bwd | graph memory MiB |")
    print("|---|---|---|---|---|---|---|---|---|")
    for task, (pts, weights, proj, icp_params) in profile_windows(params_path).items():
        pts, weights = pts.to(device), weights.to(device)
        default = f"window {icp_params.window}" if icp_params.window > 1 else icp_params.association
        variants = [(f"before: {before}, difference normals",
                     {"association": before, "organised_normals": "differences", "window": 1,
                      "pairs": "sequential", "solver": "torch"}),
                    (f"default: {default}, {icp_params.pairs} pairs", {"solver": "torch"}),
                    ("default, compiled solver (the soft LM's kernel)", {"solver": "compiled"}),
                    ("projective, PCA normals", {"association": "projective", "window": 1,
                                                 "organised_normals": "window", "solver": "torch"}),
                    ("window 3, PCA normals", {"association": "projective", "window": 3,
                                               "organised_normals": "window", "solver": "torch"}),
                    ("compiled solver (Open3D): nearest, PCA normals", {"association": "nearest", "solver": "compiled",
                                                              "organised_normals": "window"})]
        today = None  # forward+backward ms of the first variant (the first choice), unroll
        for name, update in variants:
            for backward in ("unroll", "implicit") if update["solver"] == "torch" else ("implicit",):
                for its in sorted({iterations, *(k * iterations for k in memory_scales)}):
                    config = SlamParams(icp=icp_params.model_copy(update={**update, "backward": backward,
                                                                          "iterations": its}))
                    with torch.no_grad():
                        ref = odometry(pts, weights, config=config.icp, projection=proj)
                    noisy = pts + 0.02 * torch.randn(pts.shape, generator=torch.Generator().manual_seed(0)).to(device)

                    def loss(config=config, ref=ref, noisy=noisy, pts=pts, weights=weights, proj=proj):
                        p = noisy.clone().requires_grad_(True)
                        w = weights.clone().requires_grad_(True)
                        return slam_loss(p, pts, w, weights, config=config, projection=proj, reference=ref)

                    mib = graph_bytes(loss, device) / 2**20
                    if its != iterations:
                        print(f"| {task} | {tuple(pts.shape)} | {name} | {backward} | {its} | | | | {mib:.1f} |")
                        continue
                    with torch.no_grad():
                        fwd = timed(loss, repeats)[1]  # CPU time: wall time swings with the machine's load
                    both = timed(lambda loss=loss: loss().backward(), repeats)[1]
                    today = today or both
                    print(f"| {task} | {tuple(pts.shape)} | {name} | {backward} | {its} | {fwd:.0f} | {both:.0f} | "
                          f"{both / today:.2f} | {mib:.1f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--voxel", type=float, default=0.5)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (Open3D keeps its own)")
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--params", type=Path, default=DEFAULT_PARAMS, help="the profile of the SLAM windows")
    parser.add_argument("--windows-only", action="store_true", help="only the profile's SLAM windows (4.)")
    args = parser.parse_args()
    device = torch.device(args.device)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    load = f"{os.getloadavg()[0]:.2f}"
    if args.windows_only:
        slam_window_figures(args.params, args.iterations, args.repeats, device)
        return
    raw = load_scans(args.data)
    scans = [downsample(p, args.voxel) for p in raw]
    pairs = [(scans[i + 1], scans[i]) for i in range(len(scans) - 1)]
    print(f"{len(pairs)} KITTI pairs, voxel {args.voxel} m: {np.mean([len(s) for s, _ in pairs]):.0f} points a scan; "
          f"{args.iterations} iterations; device {device}; torch threads {torch.get_num_threads()}")
    base = IcpParams(iterations=args.iterations)  # the default solver: Open3D on clouds

    def tensors(src, tgt):
        return (torch.from_numpy(src).float().to(device)[None], torch.from_numpy(tgt).float().to(device)[None])

    # 1. time per pair
    rows: dict[str, list[tuple[float, float]]] = {}
    for src, tgt in pairs:
        for name, ms in time_pair(src, tgt, *tensors(src, tgt), base, args.repeats, device).items():
            rows.setdefault(name, []).append(ms)
    o3d_wall, o3d_cpu = np.mean(rows["open3d"], axis=0)
    print(f"\nmedian of {args.repeats} interleaved rounds per pair, mean over pairs; load before: {load}, "
          f"after: {os.getloadavg()[0]:.2f}")
    print("| method | wall ms per pair | x Open3D (wall) | per-pair x Open3D (wall, min-max) | CPU ms per pair | "
          "x Open3D (CPU) | target |")
    print("|---|---|---|---|---|---|---|")
    for name, values in rows.items():
        wall, cpu = np.mean(values, axis=0)
        each = [v[0] / o[0] for v, o in zip(values, rows["open3d"], strict=True)]
        print(f"| {name} | {wall:.1f} | {wall / o3d_wall:.2f} | {min(each):.2f}-{max(each):.2f} | {cpu:.1f} | "
              f"{cpu / o3d_cpu:.2f} | {TARGETS[name]} |")

    # 2. autograd memory
    s, t = tensors(*pairs[0])
    print("\n| solver | backward | iterations | graph memory MiB |")
    print("|---|---|---|---|")
    for solver, mode in (("torch", "unroll"), ("torch", "implicit"), ("compiled", "implicit")):
        for iterations in (10, 40):
            params = base.model_copy(update={"solver": solver, "backward": mode, "iterations": iterations})
            w = torch.ones(s.shape[:-1], device=device, requires_grad=True)
            mib = graph_bytes(lambda params=params, w=w: icp(s, t, w, config=params).transform, device) / 2**20
            print(f"| {solver} | {mode} | {iterations} | {mib:.1f} |")

    # 3. step gates: distance to Open3D's converged solution
    converged = [open3d_icp(src, tgt, 100, base.max_distance) for src, tgt in pairs]
    print("\n| solver: gate | step_sharpness | iterations | trans error cm | rot error deg | final residual cm^2 |")
    print("|---|---|---|---|---|---|")
    for gate, sharpness in (("open3d", 1.0), ("paper", 1.0), ("accept", 1.0), ("accept", 100.0), ("accept", 1e4)):
        for iterations in (3, 5, 10):
            solver = {"solver": "compiled"} if gate == "open3d" else {"solver": "torch", "gate": gate}
            params = base.model_copy(update={**solver, "step_sharpness": sharpness, "iterations": iterations})
            errs, resid = [], []
            for (src, tgt), ref in zip(pairs, converged, strict=True):
                with torch.no_grad():
                    result = icp(*tensors(src, tgt), config=params)
                errs.append(pose_error(result.transform[0].double().cpu().numpy(), ref))
                resid.append(float(result.error[0]) * 1e4)
            dt, dr = np.mean(errs, axis=0)
            label = gate if gate == "open3d" else f"torch: {gate}"
            print(f"| {label} | {sharpness:g} | {iterations} | {dt * 100:.2f} | {dr:.3f} | {np.mean(resid):.2f} |")

    # 4. the training case: the default profile's SLAM windows
    slam_window_figures(args.params, args.iterations, args.repeats, device)

if __name__ == "__main__":
    main()
