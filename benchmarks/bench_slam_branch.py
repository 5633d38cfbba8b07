"""Does the SLAM branch's odometry see the true motion on model outputs? Accuracy and time of each ICP
association / normal choice on target scans and on scans degraded like model outputs.

Scans: sequences of the synthetic benchmark (`diffslam.data.sim`, the default params' `carla64` sensor),
the static sweeps through the AE/DSLR preprocessing (rows 5:45, every 2nd column -> 40 x 256, holes filled,
then back to metric xyz): exactly the target scans of the AE/DSLR SLAM branch. Degradations of those scans,
like what a model outputs: independent range noise (sigma 0.05, 0.1, 0.2 m along each ray), a low-pass
range image (3 x 3 and 7 x 7 box blur of the polar image, azimuth wrapping), 30 % of the pixels dropped at random.
Each consecutive pair (scan t registered to scan t-1, both from the same condition, identity start, all pairs
of a condition in one batched ICP call) is compared with the true relative sensor pose:
  length error = | |t_est| - |t_true| | / |t_true|  (target: median <= 20 %)
  heading error = |yaw_est - yaw_true| in degrees   (target: median <= 0.5 deg)
  trans error   = |t_est - t_true| / |t_true|       (the full translation error, for reference)
and the forward time per pair (ms, wall, this process, same run for every method).

Model outputs (`--outputs DIR`, written from trained runs by `bench_slam_branch_models.py`): every `*.npz` file of DIR
is one sequence of a model's output scans:
  points         (T, H, W, 3) float, metres, each scan in its sensor frame, zeros where no return
                 (e.g. `RangeLayout.to_xyz` of a model's decoded polar images; GndNet: the scan's points)
  poses          (T, 4, 4) float, true sensor-to-world poses of the T scans
  elevation_deg  (H,) float, the beam elevation of each row (the projection of the organised scans)
  weights        optional (T, H, W) float in [0, 1] (GndNet's predicted non-ground weights; absent: 1)
  target_points  optional (T, H, W, 3), the matching target scans (then reported too, as "<name>:target")
  target_weights optional (T, H, W), their weights
The width W of the projection is taken from `points`; consecutive scans are registered pairwise as above.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_slam_branch.py [--frames 12] [--sequences 2]
        [--iterations 10] [--outputs DIR] [--only CONDITION]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from diffslam.config.data import DataParams
from diffslam.config.slam import IcpParams
from diffslam.data.projection import SphericalProjection
from diffslam.data.sim.world import simulate_sequence
from diffslam.experiments.range_images.config import PreprocessParams
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, to_polar
from diffslam.experiments.slam_branch.check import relative_truth, step_errors
from diffslam.slam import icp

METHODS: dict[str, dict] = {
    "projective (today)": {"association": "projective", "window": 1, "organised_normals": "differences"},
    "projective + PCA normals": {"association": "projective", "window": 1, "organised_normals": "window"},
    "window 3": {"association": "projective", "window": 3, "organised_normals": "differences"},
    "window 3 + PCA normals": {"association": "projective", "window": 3, "organised_normals": "window"},
    "window 5 + PCA normals": {"association": "projective", "window": 5, "organised_normals": "window"},
    "kd-tree nearest": {"association": "nearest", "organised_normals": "differences", "solver": "torch"},
    "kd-tree nearest + PCA normals": {"association": "nearest", "organised_normals": "window", "solver": "torch"},
    "compiled solver (Open3D, nearest) + PCA normals": {"association": "nearest", "organised_normals": "window",
                                                        "solver": "compiled"},
}


def blur(polar: torch.Tensor, k: int = 3) -> torch.Tensor:
    """(T, 2, h, w) polar images -> k x k box-blurred (azimuth wraps, rows replicate): a low-pass output."""
    r = k // 2
    padded = F.pad(F.pad(polar, (r, r, 0, 0), mode="circular"), (0, 0, r, r), mode="replicate")
    return F.avg_pool2d(padded, k, stride=1)


def range_noise(xyz: torch.Tensor, sigma: float, g: torch.Generator) -> torch.Tensor:
    """Independent Gaussian noise of `sigma` metres along each ray of (T, h, w, 3) points."""
    r = xyz.norm(dim=-1, keepdim=True)
    noise = sigma * torch.randn(r.shape, generator=g, dtype=xyz.dtype)
    return torch.where(r > 0, xyz * (1 + noise / r.clamp_min(1e-9)), xyz)


def dropout(xyz: torch.Tensor, fraction: float, g: torch.Generator) -> torch.Tensor:
    """(T, h, w, 3) points with `fraction` of the pixels set to zero (no return) at random."""
    keep = torch.rand(xyz.shape[:-1], generator=g) >= fraction
    return xyz * keep[..., None]


def register_pairs(scans: torch.Tensor, weights: torch.Tensor | None, params: IcpParams,
                   projection: SphericalProjection) -> tuple[torch.Tensor, float]:
    """All consecutive pairs of (S, T, h, w, 3) sequences in one batched ICP call -> ((S * (T-1), 4, 4)
    steps, seconds of the call)."""
    src, tgt = scans[:, 1:].flatten(0, 1), scans[:, :-1].flatten(0, 1)
    sw = tw = None
    if weights is not None:
        sw, tw = weights[:, 1:].flatten(0, 1), weights[:, :-1].flatten(0, 1)
    tic = time.perf_counter()
    with torch.no_grad():
        T = icp(src, tgt, sw, tw, config=params, projection=projection).transform
    return T, time.perf_counter() - tic


def simulated_conditions(frames: int, sequences: int) -> tuple[dict[str, torch.Tensor], torch.Tensor,
                                                                   SphericalProjection]:
    """{condition: (S, T, 40, 256, 3) scans}, (S * (T-1), 4, 4) true steps, the crop's projection."""
    data = DataParams()
    sensor = data.set_params("carla64").sensor
    pre = PreprocessParams()
    crop = pre.crop["carla64"]
    full = SphericalProjection.uniform(sensor.beams, sensor.fov_up_deg, sensor.fov_down_deg, sensor.width)
    polars, truths = [], []
    for s in range(sequences):
        seq = simulate_sequence(data, sensor, frames, np.random.default_rng(1000 + s), desc=f"sequence {s}")
        polars.append(seq.static)
        truths.append(relative_truth(seq.poses))
    scale = planar_maximum(np.concatenate(polars), pre)
    layout = RangeLayout.from_sensor(full, crop, scale)
    polar = torch.stack([torch.from_numpy(to_polar(p, crop, pre, scale)) for p in polars])  # (S, T, 2, h, w)
    xyz = layout.to_xyz(polar)
    g = torch.Generator().manual_seed(0)
    conditions = {"targets": xyz}
    for sigma in (0.05, 0.1, 0.2):
        conditions[f"range noise {sigma} m"] = range_noise(xyz, sigma, g)
    for k in (3, 7):
        conditions[f"blurred {k}x{k}"] = layout.to_xyz(blur(polar.flatten(0, 1), k).view_as(polar))
    conditions["30% dropped"] = dropout(xyz, 0.3, g)
    return conditions, torch.cat(truths), layout.projection


def npz_conditions(folder: Path) -> list[tuple[str, torch.Tensor, torch.Tensor | None, torch.Tensor,
                                               SphericalProjection]]:
    """(name, (1, T, H, W, 3) scans, weights or None, (T-1, 4, 4) true steps, projection) per file and
    kind (outputs, and targets where the file holds them)."""
    out = []
    for path in sorted(folder.glob("*.npz")):
        z = np.load(path)
        pts = torch.from_numpy(z["points"]).float()
        proj = SphericalProjection(tuple(float(e) for e in z["elevation_deg"]), pts.shape[2])
        truth = relative_truth(z["poses"])
        for kind, pkey, wkey in (("output", "points", "weights"), ("target", "target_points", "target_weights")):
            if pkey not in z:
                continue
            w = torch.from_numpy(z[wkey]).float()[None] if wkey in z else None
            out.append((f"{path.stem}:{kind}", torch.from_numpy(z[pkey]).float()[None], w, truth, proj))
    return out


def report(name: str, scans: torch.Tensor, weights: torch.Tensor | None, truth: torch.Tensor,
           projection: SphericalProjection, iterations: int) -> None:
    """Print one row per method for one condition."""
    for method, update in METHODS.items():
        params = IcpParams(iterations=iterations, **update)
        T, seconds = register_pairs(scans, weights, params, projection)
        err = step_errors(T, truth)
        med = np.median(err, axis=0)
        print(f"| {name} | {method} | {100 * med[0]:.1f} | {med[1]:.3f} | {100 * med[2]:.1f} | "
              f"{1e3 * seconds / len(T):.1f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=12, help="scans per simulated sequence")
    parser.add_argument("--sequences", type=int, default=2, help="simulated sequences")
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--outputs", type=Path, default=None, help="folder of model-output .npz files")
    parser.add_argument("--only", default="", help="only the simulated conditions whose name contains this")
    args = parser.parse_args()
    torch.manual_seed(0)
    print(f"ICP {args.iterations} iterations, identity start, torch threads {torch.get_num_threads()}")
    print("| scans | method | median length error % | median heading error deg | median trans error % | "
          "ms per pair |")
    print("|---|---|---|---|---|---|")
    if args.sequences > 0:
        conditions, truth, projection = simulated_conditions(args.frames, args.sequences)
        for name, scans in conditions.items():
            if args.only not in name:
                continue
            report(name, scans, None, truth, projection, args.iterations)
    if args.outputs is not None:
        for name, scans, weights, truth, projection in npz_conditions(args.outputs):
            report(name, scans, weights, truth, projection, args.iterations)
    print(f"targets: median length error <= 20 %, heading error <= 0.5 deg "
          f"(true steps: median {float(truth[:, :3, 3].norm(dim=-1).median()):.2f} m)"
          if args.sequences > 0 else "targets: median length error <= 20 %, heading error <= 0.5 deg")


if __name__ == "__main__":
    main()
