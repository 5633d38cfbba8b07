"""Fabricated pipeline outputs (tables, records, curves, poses, figure samples) for testing the report notebooks.

The values are random around the paper's cells: they test that the notebooks read and draw these formats,
nothing about the science. Every table but Table 3 also holds its reference rows (one seed), which the
baseline beats; Table 3 holds its navigation references on every seed, scaled so that the baseline beats the
dynamic input and the odometry tracks the true static scans.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd

from diffslam.experiments.declared import TABLES
from diffslam.results.records import write_results

TABLE_FILES = {spec.name: spec.stem for spec in TABLES}
PAPER = {(spec.name, *cell): value for spec in TABLES for cell, value in spec.paper.items()}
REFERENCES = {spec.name: spec.references for spec in TABLES if spec.references}
NAVIGATION_SCALE = {"dynamic_input": 3.0, "true_static": 0.2, "oracle_fill": 0.25, "oracle_delete": 0.4}
"""Table 3's references around the paper's slam cell: a dynamic input the baseline beats, tracked true static scans."""


def write_fake_outputs(root: Path, seeds: int = 3) -> None:
    """Write every file the report notebooks read under `root` (laid out as the repository's)."""
    rng = np.random.default_rng(0)
    rows = []
    for (table, dataset, run, metric, variant), value in PAPER.items():
        variants = [variant] + (["dynamic_input", "true_static", "oracle_fill", "oracle_delete"]
                                if table == "table3" and variant == "slam" else [])
        metrics = [metric] + ([f"kiss_{metric}"] if table == "table3" else [])  # Table 3's second odometry
        for v in variants:
            scale = NAVIGATION_SCALE.get(v, 1.0)
            for seed in range(seeds):
                rows += [(table, dataset, run, m, v, seed, scale * value * (1 + 0.05 * rng.normal()))
                         for m in metrics]
        if variant == "baseline" and table in REFERENCES:  # references the baseline beats, one seed each
            worse = 0.5 if metric in ("miou", "precision", "recall") else 2.0
            rows += [(table, dataset, run, metric, ref, 0, value * worse) for ref in REFERENCES[table]]
    records = pd.DataFrame(rows, columns=["table", "dataset", "run", "metric", "variant", "seed", "value"])
    for table, stem in TABLE_FILES.items():
        write_results(records[records.table == table], root / "tables" / f"{stem}.csv",
                      root / "metrics" / "records" / f"{stem}.csv")
    for model in ("gndnet", "dslr", "ae"):
        for variant in ("baseline", "slam"):
            slam = [variant == "slam" and e > 2 and e % 2 == 0 for e in range(1, 7)]
            curve = pd.DataFrame({"epoch": range(1, 7), "slam": [int(s) for s in slam],
                                  "loss_model": np.linspace(2, 1, 6),
                                  "loss_slam": [0.3 if s else np.nan for s in slam]})
            path = root / "metrics" / "curves" / model / variant / "seed0.csv"
            path.parent.mkdir(parents=True, exist_ok=True)
            curve.to_csv(path, index=False)
    steps = np.arange(30.0)
    carla_0 = [("ground_truth", 0.0)] + [(f"baseline_seed{k}", 0.5 - 0.1 * k) for k in range(seeds)] + [
        ("slam_seed0", 0.2), ("slam_seed1", 0.3), ("true_static", 0.1)]
    for variant, noise in carla_0:
        poses = np.tile(np.eye(4), (30, 1, 1))
        poses[:, 0, 3] = steps + noise * np.sin(steps / 5)
        poses[:, 1, 3] = 0.02 * steps**2
        for folder in ("", "kiss_icp"):  # the primary odometry's, then KISS-ICP's
            path = root / "metrics" / "trajectories" / "carla64" / "0" / folder / f"{variant}.txt"
            if folder and variant == "ground_truth":
                continue
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savetxt(path, poses[:, :3, :4].reshape(30, 12))
    nav_runs = {(d, r) for (t, d, r, _, _) in PAPER if t == "table3"} - {("carla64", "0")}
    for dataset, run in sorted(nav_runs):  # the other navigation runs: the truth and each baseline seed
        for variant, stretch in [("ground_truth", 1.0)] + [(f"baseline_seed{k}", 0.95) for k in range(seeds)]:
            poses = np.tile(np.eye(4), (30, 1, 1))
            poses[:, 0, 3] = stretch * steps
            path = root / "metrics" / "trajectories" / dataset / run / f"{variant}.txt"
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savetxt(path, poses[:, :3, :4].reshape(30, 12))
    stats = {name: {"summary": {"dynamic_pixel_share": share, "co_moving_share": 0.6, "cpu_isa": "avx2"},
                    "sequences": {}} for name, share in (("carla64", 0.3), ("ard16", 0.2))}
    (root / "metrics" / "dataset.json").write_text(json.dumps(stats))
    figures = root / "reports" / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    grid = rng.normal(size=(2, 20, 20))
    np.savez(figures / "gndnet_elevation.npz", true=grid, baseline=grid + 0.2, slam=grid + 0.1)
    image = rng.uniform(size=(2, 16, 64))
    np.savez(figures / "dslr_range_images.npz", dynamic=image, baseline=image, slam=image, static=image)
    np.savez(figures / "ae_range_images.npz", input=image, baseline=image, slam=image)
    ablations = pd.DataFrame([("gamma", "gndnet.training.gamma", g, g == "1.0", 0, "mse", rng.uniform())
                              for g in ("0.1", "1.0", "10.0")],
                             columns=["factor", "key", "setting", "is_default", "seed", "metric", "value"])
    ablations.to_csv(root / "metrics" / "ablations.csv", index=False)
