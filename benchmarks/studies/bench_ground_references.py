"""How hard the benchmark's ground task is: two predictors that see no learning, under GndNet's protocol.

Simulates GndNet's set (`gndnet.dataset`, the synthetic SemanticKITTI stand-in `kitti` by default) exactly as
`diffslam prepare` does, builds the frames GndNet trains and tests on (`diffslam.experiments.gndnet.frames`), and
scores with GndNet's evaluation (`diffslam.experiments.gndnet.evaluation`: MSE over cells with true ground points, m^2;
ground IoU, precision, recall at tau = `gndnet.selection.tau`):

- `constant_elevation`: the training split's mean elevation in every cell (over the every `frame_step`-th
  training frames GndNet trains on), the same map for every test frame;
- `ransac_plane`: Open3D's `PointCloud.segment_plane` on each test scan's returns over the model grid
  (distance threshold `--ransac-threshold` m, 3-point samples, `--ransac-iterations`); a plane steeper than
  30 degrees (a wall) is discarded with its inliers and the search repeated. The plane's height at each cell
  centre is the predicted elevation, so it also decides which points are ground (z <= plane + tau).

Also prints the RMS of the true test elevation (cells with ground points) about the constant map and about
each frame's least-squares plane through its true elevation: how far from "a constant" and from "a plane"
the ground is.

    OMP_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/studies/bench_ground_references.py
        [--params params.yaml]
        [--train 7] [--test 4] [--frames N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import open3d as o3d
import torch

from diffslam.data.frame import GROUND
from diffslam.data.grid import GridSpec
from diffslam.data.prepare import sequence_rng
from diffslam.data.sim.world import simulate_sequence
from diffslam.experiments.catalogue import load_params
from diffslam.experiments.gndnet.evaluation import evaluate_frames, summarise
from diffslam.experiments.gndnet.frames import GroundFrame, frames_from_sequence, model_grid
from diffslam.metrics.ground import ground_cells

MAX_TILT_COS = np.cos(np.deg2rad(30.0))


class _Seq:
    """The fields of `diffslam.data.benchmark.Sequence` that `frames_from_sequence` reads."""

    def __init__(self, name, sim):
        self.name, self.dynamic, self.labels, self.elevation = name, sim.dynamic, sim.labels, sim.elevation


def simulate_frames(params, names: list[str], split: str, frames: int | None, step: int) -> list[GroundFrame]:
    """GndNet frames (every `step`-th) of the set's sequences `names`, simulated as `prepare` would."""
    set_name = params.gndnet.dataset
    sp = params.data.set_params(set_name)
    out = []
    for name in names:
        sim = simulate_sequence(params.data, sp.sensor, sp.frames[split], sequence_rng(params.data.seed, set_name,
                                name), desc=f"{set_name}/{name}", sweeps=frames)
        out += frames_from_sequence(_Seq(name, sim), GridSpec(**params.data.grid.model_dump()), params.gndnet.grid,
                                    step)
    return out


def ransac_plane(frame: GroundFrame, grid: GridSpec, threshold: float, iterations: int) -> torch.Tensor:
    """(nx, ny) elevation of the most supported near-horizontal plane through the frame's returns."""
    pts = frame.points[:, :3].numpy().astype(np.float64)
    pts = pts[(frame.cells >= 0).numpy()]
    xc, yc = grid.centres()
    x, y = np.meshgrid(xc, yc, indexing="ij")
    for _ in range(3):
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        (a, b, c, d), inliers = cloud.segment_plane(threshold, 3, iterations)
        if abs(c) >= MAX_TILT_COS * np.linalg.norm((a, b, c)):
            return torch.from_numpy((-(a * x + b * y + d) / c).astype(np.float32))
        pts = np.delete(pts, inliers, axis=0)
    raise RuntimeError(f"{frame.source}: no near-horizontal plane found")


def plane_rms(frames: list[GroundFrame], grid: GridSpec) -> float:
    """RMS (m) of the true elevation about each frame's least-squares plane, over cells with ground points."""
    xc, yc = grid.centres()
    x, y = np.meshgrid(xc, yc, indexing="ij")
    sq = []
    for f in frames:
        cells = ground_cells(f.points[:, :3].numpy(), f.labels.numpy() == GROUND, grid)
        a = np.stack((x[cells], y[cells], np.ones(cells.sum())), 1)
        z = f.elevation.numpy()[cells]
        coef, *_ = np.linalg.lstsq(a, z, rcond=None)
        sq.append((z - a @ coef) ** 2)
    return float(np.sqrt(np.concatenate(sq).mean()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--train", type=int, default=None, help="first N training sequences (default all)")
    parser.add_argument("--test", type=int, default=None, help="first N test sequences (default all)")
    parser.add_argument("--frames", type=int, default=None, help="first N sweeps of each sequence (default all)")
    parser.add_argument("--ransac-threshold", type=float, default=0.1, help="inlier distance, metres")
    parser.add_argument("--ransac-iterations", type=int, default=1000)
    args = parser.parse_args()
    params = load_params(args.params)
    o3d.utility.random.seed(0)
    sp = params.data.set_params(params.gndnet.dataset)
    grid, tau = model_grid(params.gndnet.grid), params.gndnet.selection.tau
    start = time.process_time()
    train = simulate_frames(params, sp.splits["train"][:args.train], "train", args.frames, params.gndnet.frame_step)
    test = simulate_frames(params, sp.splits["test"][:args.test], "test", args.frames, 1)
    print(f"simulated {len(train)} training and {len(test)} test frames in {time.process_time() - start:.1f} CPU s")
    constant = torch.nanmean(torch.stack([f.elevation for f in train]), dim=0)
    results = {
        "constant_elevation": summarise(evaluate_frames(lambda fs: constant.expand(len(fs), *constant.shape),
                                                        test, grid, tau)),
        "ransac_plane": summarise(evaluate_frames(
            lambda fs: torch.stack([ransac_plane(f, grid, args.ransac_threshold, args.ransac_iterations)
                                    for f in fs]), test, grid, tau)),
    }
    print(f"{'predictor':<20} {'MSE_m2':>8} {'IoU':>7} {'prec':>7} {'recall':>7} {'frames':>6}")
    for name, r in results.items():
        print(f"{name:<20} {r['mse']:8.4f} {r['miou']:7.4f} {r['precision']:7.4f} {r['recall']:7.4f} {r['frames']:6d}")
    print(f"true elevation about each frame's least-squares plane: RMS {plane_rms(test, grid):.3f} m")


if __name__ == "__main__":
    main()
