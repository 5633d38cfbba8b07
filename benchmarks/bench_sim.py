"""Frames per second of the LiDAR simulator for both sensors, against a brute-force baseline.

For each sensor of the default params (the 64-beam `carla64` one and the 16-beam `ard16` one) it simulates a
short drive and prints sweeps per second (CPU time of this process, so that other load on the machine matters
less; wall time beside it; the world's set-up is included). The baseline, measured in the same run on the same
sweeps, intersects every ray with every primitive in range (no pixel-window culling); the ratio is the
culling's speed-up of a whole sweep.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_sim.py [--frames 30] [--baseline-frames 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import diffslam.data.sim.lidar as lidar_module
from diffslam.config.data import DataParams
from diffslam.data.sim.raycast import Hits, cast_shapes
from diffslam.data.sim.world import simulate_sequence


def brute_force_shapes(origin, rot, dirs, groups, elevation, width, max_range) -> Hits:
    """Nearest primitive hit per ray, testing every (ray, primitive in range) pair (same signature as
    `cast_shapes`)."""
    best = Hits.none(len(dirs))
    rays = np.arange(len(dirs))
    for group in groups:
        near = np.flatnonzero(np.linalg.norm(group.centre - origin, axis=1) < max_range + group.radius())
        for chunk in np.array_split(near, max(1, len(near) // 8)):
            if not len(chunk):
                continue
            t, cos = group.intersect(origin, dirs[np.repeat(rays, len(chunk))], np.tile(chunk, len(dirs)))
            t, cos = t.reshape(len(dirs), len(chunk)), cos.reshape(len(dirs), len(chunk))
            j = np.argmin(t, axis=1)
            best = best.merge(Hits(t[rays, j], group.label[chunk[j]].astype(np.int8), group.albedo[chunk[j]],
                                   cos[rays, j]))
    return best


def cpu_seconds(fn, *args) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of calling `fn(*args)`."""
    cpu, wall = time.process_time(), time.perf_counter()
    fn(*args)
    return time.process_time() - cpu, time.perf_counter() - wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="sweeps of the simulator run")
    parser.add_argument("--baseline-frames", type=int, default=3, help="sweeps of the (slow) baseline run")
    args = parser.parse_args()
    data = DataParams()
    for set_name in ("carla64", "ard16"):
        sensor = data.set_params(set_name).sensor
        label = f"{set_name} ({sensor.beams} beams x {sensor.width} columns)"

        def run(frames: int, s=sensor) -> None:
            simulate_sequence(data, s, frames, np.random.default_rng(0))

        cpu, wall = cpu_seconds(run, args.frames)
        print(f"{label}: {args.frames / cpu:6.1f} sweeps/s CPU, {args.frames / wall:6.1f} wall ({args.frames} sweeps)")
        n = args.baseline_frames
        lidar_module.cast_shapes = brute_force_shapes
        try:
            base, _ = cpu_seconds(run, n)
        finally:
            lidar_module.cast_shapes = cast_shapes
        culled, _ = cpu_seconds(run, n)
        print(f"{label}: baseline without culling {n / base:6.2f} sweeps/s CPU, culled {n / culled:6.2f}:"
              f" x{base / culled:.1f} ({n} sweeps each)")


if __name__ == "__main__":
    main()
