"""The realism figures of `diffslam.data.stats` on simulated sequences, without writing a benchmark to disk.

Simulates the first `--sequences` sequences of each split of each set in `--sets` exactly as `diffslam prepare`
does (the first `--frames` sweeps of each, when given) and prints per sequence the label shares, the hidden
share of the static scene, the drive (length, turning, pitch and roll spread) and the ground figures
(`elevation_figures`: spread of the sensor-frame elevation, RMS about each frame's plane, RMS about the
mean map of the simulated sequences of the set), then the set summaries (`summarise`). It also prints the CPU
seconds the simulation took, for comparing generators on the same subset.

    OMP_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/studies/bench_realism.py [--params params.yaml]
        [--sets kitti carla64] [--sequences 2] [--frames 40]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from diffslam.data.grid import GridSpec
from diffslam.data.prepare import sequence_rng
from diffslam.data.sim.world import simulate_sequence
from diffslam.data.stats import sequence_figures, summarise
from diffslam.experiments.catalogue import load_params

COLUMNS = ("ground_share", "static_share", "dynamic_share", "hidden_static_share_mean", "length_m", "turning_deg",
           "pitch_std_deg", "roll_std_deg", "elevation_std_m", "elevation_plane_rms_m", "elevation_constant_rms_m")
HEADS = ("ground", "static", "dyn", "hidden", "len_m", "turn_deg", "pitch_sd", "roll_sd", "elev_sd", "plane_rms",
         "const_rms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--sets", nargs="*", default=["kitti", "carla64"])
    parser.add_argument("--sequences", type=int, default=2, help="first N sequences of each split")
    parser.add_argument("--frames", type=int, default=None, help="first N sweeps of each sequence")
    args = parser.parse_args()
    params = load_params(args.params)
    data, grid = params.data, GridSpec(**params.data.grid.model_dump())
    total_cpu, total_sweeps = 0.0, 0
    for set_name in args.sets:
        sp = data.set_params(set_name)
        arrays = {}
        for split, names in sp.splits.items():
            for name in names[:args.sequences]:
                start = time.process_time()
                sim = simulate_sequence(data, sp.sensor, sp.frames[split], sequence_rng(data.seed, set_name, name),
                                        desc=f"{set_name}/{name}", sweeps=args.frames)
                total_cpu += time.process_time() - start
                total_sweeps += len(sim.labels)
                arrays[name] = {"labels": sim.labels, "dyn_range": sim.dynamic[..., 3], "sta_range": sim.static[..., 3],
                                "poses": sim.poses, "elevation": sim.elevation}
        constant = np.nanmean(np.concatenate([a["elevation"] for a in arrays.values()]), axis=0)
        figures = {name: sequence_figures(a, data.ego.rate_hz, grid, constant) for name, a in arrays.items()}
        print(f"{set_name:<10}" + "".join(f"{h:>10}" for h in HEADS))
        for name, f in figures.items():
            print(f"  {name:<8}" + "".join(f"{f[c]:10.3f}" for c in COLUMNS))
        summary = summarise(figures)
        print(f"  {'summary':<8}" + "".join(f"{summary[c]:10.3f}" if c in summary else f"{'':>10}" for c in COLUMNS))
    print(f"simulated {total_sweeps} sweeps in {total_cpu:.1f} CPU s ({total_sweeps / total_cpu:.1f} sweeps/s)")


if __name__ == "__main__":
    main()
