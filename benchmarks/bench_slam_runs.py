"""Whether the benchmark's SLAM runs can be tracked: KISS-ICP on the true static scans of every navigation run.

Table 3 compares KISS-ICP on DSLR's translations with KISS-ICP on the true static scans (`true_static`); a run
that KISS-ICP cannot track even on the true static scans says nothing about the translations. For each run of
`navigation.runs` this simulates the run's world exactly as `diffslam prepare` does (same seed, set and name)
and casts its first `navigation.max_frames` sweeps, then runs KISS-ICP (`diffslam.navigation`) on

- `pipeline`: the static scans through Table 3's crop and polar preprocessing (`range_images.preprocess`), as the
  `true_static` reference of `diffslam.experiments.dslr.navigation` sees them;
- `full`: the full static scans (every beam and column), to tell a crop effect from a scene effect.

It prints per run the driven length (m) and summed turning (deg), ATE rmse (m, `navigation.align`) and RPE
translation rmse (m) of both, and the frame where the pipeline estimate's step error is largest.

    OMP_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/bench_slam_runs.py [--params params.yaml]
        [--frames N] [--runs carla64:0 ard16:3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from diffslam.navigation import kiss_icp_poses

from diffslam.config import load_params
from diffslam.data.prepare import sequence_rng
from diffslam.data.sim.lidar import projection_of
from diffslam.data.sim.world import simulate_sequence
from diffslam.data.stats import trajectory_figures
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, to_polar
from diffslam.metrics.trajectory import trajectory_report


def split_of(sp, run: str) -> str:
    """The split that holds sequence `run` of a set (its frame count depends on it)."""
    return next(split for split, names in sp.splits.items() if run in names)


def pipeline_points(static: np.ndarray, params, dataset: str) -> np.ndarray:
    """(T, h, w, 3) metres: static scans (T, H, W, 5) through Table 3's crop, polar conversion and hole filling."""
    crop, pre = params.range_images.preprocess.crop[dataset], params.range_images.preprocess
    scale = planar_maximum(static, pre)
    polar = torch.from_numpy(to_polar(static, crop, pre, scale, dataset))
    layout = RangeLayout.from_sensor(projection_of(params.data.set_params(dataset).sensor), crop, scale)
    xyz = layout.to_xyz(polar).double().numpy()
    xyz[(polar[:, 0] <= 0).numpy()] = 0.0
    return xyz


def relative_to_first(poses: np.ndarray) -> np.ndarray:
    return np.linalg.inv(poses[0]) @ poses


def worst_step(est: np.ndarray, truth: np.ndarray) -> tuple[int, float]:
    """(frame, metres): where the estimate's frame-to-frame translation differs most from the truth's."""
    rel_e = np.linalg.inv(est[:-1]) @ est[1:]
    rel_t = np.linalg.inv(truth[:-1]) @ truth[1:]
    err = np.linalg.norm(rel_e[:, :3, 3] - rel_t[:, :3, 3], axis=1)
    k = int(np.argmax(err))
    return k + 1, float(err[k])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--frames", type=int, default=None, help="sweeps per run (default navigation.max_frames)")
    parser.add_argument("--runs", nargs="*", default=None, help="dataset:run pairs (default navigation.runs)")
    args = parser.parse_args()
    params = load_params(args.params)
    nav = params.navigation
    pairs = ([tuple(r.split(":")) for r in args.runs] if args.runs
             else [(d, r) for d, runs in nav.runs.items() for r in runs])
    frames = args.frames or nav.max_frames
    print(f"{'run':<11} {'length_m':>8} {'turn_deg':>8} {'ATE_pipe':>8} {'RPE_pipe':>8} {'ATE_full':>8}"
          f" {'RPE_full':>8}  worst step (frame, m)   sim s")
    for dataset, run in pairs:
        sp = params.data.set_params(dataset)
        start = time.process_time()
        seq = simulate_sequence(params.data, sp.sensor, sp.frames[split_of(sp, run)],
                                sequence_rng(params.data.seed, dataset, run), desc=f"{dataset}/{run}", sweeps=frames)
        sim_s = time.process_time() - start
        truth = relative_to_first(seq.poses)
        figures = trajectory_figures(truth, params.data.ego.rate_hz)
        pipe = kiss_icp_poses(pipeline_points(seq.static, params, dataset), nav, desc=f"{run} pipeline")
        full = kiss_icp_poses(seq.static[..., :3], nav, desc=f"{run} full")
        rep_p = trajectory_report(pipe, truth, nav.align, nav.rpe_delta)
        rep_f = trajectory_report(full, truth, nav.align, nav.rpe_delta)
        frame, err = worst_step(pipe, truth)
        print(f"{dataset + ':' + run:<11} {figures['length_m']:8.1f} {figures['turning_deg']:8.1f}"
              f" {rep_p['ate_rmse_m']:8.3f} {rep_p['rpe_trans_rmse_m']:8.3f} {rep_f['ate_rmse_m']:8.3f}"
              f" {rep_f['rpe_trans_rmse_m']:8.3f}  ({frame:3d}, {err:5.2f})          {sim_s:6.1f}", flush=True)


if __name__ == "__main__":
    main()
