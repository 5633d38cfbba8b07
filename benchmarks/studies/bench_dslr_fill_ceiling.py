"""What DSLR's default translator could reach with a perfect mask head: its fill given the true dynamic pixels.

The default translator (`dslr.model.arch: inpaint`) composes `(1 - m) * input + m * fill`; its errors come from the
mask head (pixels missed or falsely marked) and from the fill (what it puts behind an actor). This study hands each
fill (`chord`, the default, and `nearest`) the pair's own labels as the mask, so the mask head's error is zero, and
scores the result by the pipeline's own protocols, on the pipeline's own data (`diffslam prepare` first). Beside
them, `true_mask_map`: a multi-scan fill that no single-scan translator can do, the ceiling of a map-based design.
Each masked pixel takes the nearest static return that the last `--window` input scans saw along its ray (their
unmasked pixels moved into the current sensor frame by the true poses, z-buffered), and what none of them saw is
bridged by the chord; so it measures how much of what an actor hides now was visible a few scans earlier. It comes
twice: `true_mask_map` moves the earlier scans by the true poses (an oracle: on Table 3 it hands the true motion to
the odometry it is scored by), `true_mask_map_kiss` by KISS-ICP's poses on the scans with the masked pixels deleted
(`true_mask_delete`), which a real pipeline could compute. As in Table 3, only real returns become navigation points:
the scan's own, and the pixels a fill rewrote (`navigation.navigation_points`).

- Tables 2 / A1: DSLR's Chamfer distance and its dynamic / static parts per test run (`chamfer_rows`), beside
  `copy_input`, `oracle_delete` (the dynamic pixels dropped) and `oracle_fill` (replaced by the true static ones);
- Table 3: the primary odometry's (frame-to-frame ICP) ATE and travelled length on every navigation run
  (`navigation.runs`, `navigation.max_frames` frames), beside `dynamic_input`.

The labels' mask is the natural ceiling of the mask head, not a strict one: the head learns the pair-difference target
(`dynamic_mask_target`), and a mask that leaves an actor's pixels lying near the static surface can score lower with
some fills. No trained model is read. Prints two tables (markdown) and writes nothing; about 2 minutes on 2 cores.

    python benchmarks/studies/bench_dslr_fill_ceiling.py [--params params.yaml] [--part chamfer|navigation|both]
        [--window 10]
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
import torch

from diffslam.data.benchmark import open_set
from diffslam.experiments.catalogue import load_params
from diffslam.experiments.dslr.evaluation import chamfer_rows, dynamic_regions
from diffslam.experiments.dslr.frame_icp import frame_icp_poses
from diffslam.experiments.dslr.kiss_icp import kiss_icp_poses
from diffslam.experiments.dslr.navigation import navigation_points, relative_to_first, trajectory_errors
from diffslam.experiments.dslr.odometry_pool import OdometryPool
from diffslam.experiments.dslr.pipeline import dslr_splits, load_dslr_training
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, real_returns, to_polar
from diffslam.metrics.references import copy_input, oracle_delete, oracle_fill
from diffslam.models.inpainting import FILLS
from diffslam.reports.informative import path_length
from diffslam.results.records import RECORD_COLUMNS
from diffslam.workers import pinned_workers


def with_true_mask(fill: str, dynamic: torch.Tensor, region: torch.Tensor) -> torch.Tensor:
    """(N, 2, h, w) dynamic polar images with the pixels of `region` (N, h, w) bool refilled by the fill `fill`
    from the other pixels (DSLR's composition with a perfect mask; the fills keep every other pixel)."""
    return FILLS[fill](dynamic, region[:, None])


def with_map_fill(dynamic: torch.Tensor, region: torch.Tensor, poses: np.ndarray, layout: RangeLayout,
                  window: int) -> torch.Tensor:
    """(T, 2, h, w) dynamic polar images of one sequence with the pixels of `region` (T, h, w) bool filled from the
    previous `window` scans' unmasked returns (poses (T, 4, 4) sensor-to-world, metres; nearest return per pixel
    in the reduced beam model of `layout`), the rest of `region` by the chord fill. Frame 0 has no history."""
    xyz = layout.to_xyz(dynamic.double())
    seen = (dynamic[:, 0] > 0) & ~region
    out = dynamic.clone()
    missing = region.clone()
    h, w = region.shape[1:]
    for t in range(1, len(dynamic)):
        world_to_t = torch.from_numpy(np.linalg.inv(poses[t]))
        points = []
        for s in range(max(0, t - window), t):
            relative = world_to_t @ torch.from_numpy(poses[s])
            p = xyz[s][seen[s]]
            points.append(p @ relative[:3, :3].T + relative[:3, 3])
        points = torch.cat(points)
        row, col, rng = layout.projection.project(points)
        keep = row >= 0
        keep[keep.clone()] = region[t][row[keep], col[keep]]
        if not keep.any():
            continue
        pixel = row[keep] * w + col[keep]
        nearest = torch.full((h * w,), float("inf"), dtype=rng.dtype).scatter_reduce(
            0, pixel, rng[keep], reduce="amin")
        winner = keep.nonzero()[:, 0][rng[keep] == nearest[pixel]]
        target = row[winner] * w + col[winner]
        polar = torch.stack((torch.hypot(points[winner, 0], points[winner, 1]), points[winner, 2])) / layout.scale_m
        flat = out[t].reshape(2, -1)
        flat[:, target] = polar.to(flat.dtype)
        missing[t].view(-1)[target] = False
    return FILLS["chord"](out, missing[:, None])


def dataset_rows(params, dataset: str, window: int) -> list[tuple]:
    """Records (RECORD_COLUMNS) of each predictor on `dataset`'s test runs, seed 0."""
    dslr, pre, root = params.dslr, params.range_images.preprocess, params.data.root
    train = load_dslr_training(dslr, pre, root, dataset)
    bench = open_set(root, dataset)
    _, test = dslr_splits(bench, dataset)
    sequences = load_sequences(bench, test, dslr.max_eval_frames)
    poses = {name: seq.poses[:dslr.max_eval_frames] for name, seq in sequences}
    returns = {name: torch.from_numpy(real_returns(np.asarray(seq.dynamic[:dslr.max_eval_frames]), pre.crop[dataset],
                                                   pre, name)) for name, seq in sequences}
    regions = dynamic_regions(sequences, pre.crop[dataset], dslr.max_eval_frames)
    data = build_range_sequences(sequences, bench.projection, pre.crop[dataset], pre, train.layout.scale_m,
                                 dslr.max_eval_frames)
    predictors = {
        "copy_input": lambda name, d: copy_input(d),
        "oracle_delete": lambda name, d: oracle_delete(d, regions[name]),
        "oracle_fill": lambda name, d: oracle_fill(d, data.sequence(name)[1], regions[name]),
        **{f"true_mask_{fill}": (lambda name, d, f=fill: with_true_mask(f, d, regions[name])) for fill in FILLS},
        "true_mask_map": lambda name, d: with_map_fill(d, regions[name], poses[name], data.layout, window),
        "true_mask_map_kiss": lambda name, d: with_map_fill(d, regions[name], kiss_icp_poses(
            navigation_points(d, returns[name] & ~regions[name], data.layout), params.navigation.kiss_icp, name,
            False),
            data.layout, window),
    }
    rows = []
    for variant, predict in predictors.items():
        rows += chamfer_rows(data, regions, test, dataset, predict, variant, 0)
    return rows


def chamfer_table(params, window: int) -> pd.DataFrame:
    """Per test run and dataset: the Chamfer distance and its parts of each predictor (normalised units)."""
    rows = [row for dataset in params.dslr.datasets for row in dataset_rows(params, dataset, window)]
    records = pd.DataFrame(rows, columns=RECORD_COLUMNS)
    table = records.pivot_table(index=["table", "dataset", "run", "metric"], columns="variant", values="value")
    return table[["copy_input", "oracle_delete", "oracle_fill", *(f"true_mask_{fill}" for fill in FILLS),
                  "true_mask_map", "true_mask_map_kiss"]]


def navigation_table(params, window: int) -> pd.DataFrame:
    """Per navigation run: the frame-to-frame ICP's ATE (m) and travelled / true length on the dynamic input and on
    each fill with the true mask; the map fill by KISS-ICP's poses waits for those of the deleted scans."""
    nav, pre, root = params.navigation, params.range_images.preprocess, params.data.root
    pending, deleted = [], []
    with OdometryPool(pinned_workers(params.runtime)) as pool:
        for dataset, runs in nav.runs.items():
            bench, crop = open_set(root, dataset), pre.crop[dataset]
            for run in runs:
                seq = bench.load(run)
                n = min(nav.max_frames, len(seq))
                scale = planar_maximum(seq.static[:n], pre)
                layout = RangeLayout.from_sensor(bench.projection, crop, scale)
                dynamic = torch.from_numpy(to_polar(seq.dynamic[:n], crop, pre, scale, f"{dataset}/{run}"))
                region = dynamic_regions([(run, seq)], crop, n)[run]
                real = torch.from_numpy(real_returns(seq.dynamic[:n], crop, pre, f"{dataset}/{run}"))
                kept = {"dynamic_input": real, "true_mask_delete": real & ~region}
                scans = {"dynamic_input": dynamic,
                         "true_mask_delete": oracle_delete(dynamic, region),
                         **{f"true_mask_{fill}": with_true_mask(fill, dynamic, region) for fill in FILLS},
                         "true_mask_map": with_map_fill(dynamic, region, seq.poses[:n], layout, window)}
                truth = relative_to_first(seq.poses[:n])
                for name, polar in scans.items():
                    points = navigation_points(polar, kept.get(name, real | region), layout)
                    future = pool.submit(frame_icp_poses, points, nav.frame_icp, f"{run} {name}")
                    pending.append((dataset, run, name, truth, future))
                    if name == "true_mask_delete":
                        deleted.append((dataset, run, dynamic, region, real, layout, truth))
        for dataset, run, dynamic, region, real, layout, truth in deleted:
            moved = kiss_icp_poses(navigation_points(dynamic, real & ~region, layout), nav.kiss_icp, run, False)
            filled = navigation_points(with_map_fill(dynamic, region, moved, layout, window), real | region, layout)
            pending.append((dataset, run, "true_mask_map_kiss", truth,
                            pool.submit(frame_icp_poses, filled, nav.frame_icp, f"{run} true_mask_map_kiss")))
        rows = []
        for dataset, run, name, truth, future in pending:
            poses = relative_to_first(future.result())
            report = trajectory_errors(poses, truth, nav)
            rows.append((dataset, run, name, report["ate_rmse_m"], path_length(poses) / path_length(truth)))
    frame = pd.DataFrame(rows, columns=["dataset", "run", "scans", "ate_m", "travelled"])
    return frame.pivot_table(index=["dataset", "run"], columns="scans", values=["ate_m", "travelled"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--part", choices=("chamfer", "navigation", "both"), default="both")
    parser.add_argument("--window", type=int, default=10, help="scans before the current one that the map fill reads")
    args = parser.parse_args()
    params = load_params(args.params)
    if args.part in ("chamfer", "both"):
        print(chamfer_table(params, args.window).round(3).to_markdown())
    if args.part in ("navigation", "both"):
        print(navigation_table(params, args.window).round(3).to_markdown())


if __name__ == "__main__":
    main()
