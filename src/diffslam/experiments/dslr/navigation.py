"""Navigation on DSLR's translations (Table 3): two independent odometries on each SLAM run, ATE and RPE
against ground truth.

For each dataset's SLAM runs (`navigation.runs`; CARLA-64 runs 0-3, ARD-16 run 3) and each DSLR variant and
seed, the run's dynamic scans are translated, turned back into metric points, and given to two odometries that
are not the differentiable one of training: the primary frame-to-frame point-to-plane ICP (`frame_icp`, the
family of the paper's own odometry, which the co-moving traffic drags) and KISS-ICP (`kiss_icp`, a robust
local-map odometry that the co-moving traffic barely misleads). References: both on the raw dynamic scans
(`dynamic_input`) and on the true static scans (`true_static`), through the same crop as the models' inputs; and
on the scans of the oracles and the dynamic-removal methods of Table 2 (`oracle_fill`, `oracle_delete`,
`dufomap`, `visibility`; the last two with the poses of the odometry `navigation.removal_poses` on
`dynamic_input`, never the true ones). A removal method that cannot run on a run gives NaN rows, its reason
logged and in the metrics JSON's `failed`.

Which pixels become points (`navigation_points`): only real returns. The images are hole-filled for the
networks (`range_images.preprocess.fill_holes` copies each row's nearest return into the pixels without one),
and those copies, turned into points, would be arcs at a range fixed to the sensor that move with it and pull
every odometry towards standing still. So a pixel adds a point where the scan it comes from holds a return
(`preprocess.real_returns`): the raw scan's for dynamic_input and true_static; for the oracles, the static
scan's inside the dynamic region (oracle_fill) or nothing there (oracle_delete), the dynamic scan's elsewhere;
for a removal method, the dynamic scan's returns it keeps; for a translation, where the input had a return or
the translator rewrote the pixel (its mask; DSLR without a mask rewrites every pixel), unless its output there
is no return.

Errors with evo's definitions (`diffslam.metrics.trajectory`): ATE rmse (m) after `navigation.align`, RPE rmse
over `rpe_delta` frames, translation (m) and rotation (deg); the primary odometry's as `ate`, `rpe_trans`,
`rpe_rot`, KISS-ICP's as `kiss_ate`, `kiss_rpe_trans`, `kiss_rpe_rot`. Every trajectory is saved as a KITTI pose
file, `metrics/trajectories/<dataset>/<run>/<variant>[_seed<k>].txt` (the primary odometry's, beside
`ground_truth.txt`) and `.../<run>/kiss_icp/<variant>[_seed<k>].txt`, for Figure 3.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from diffslam.atomic import atomic_path
from diffslam.config.runtime import RuntimeParams
from diffslam.data.benchmark import open_set
from diffslam.data.frame import DYNAMIC
from diffslam.errors import DataError
from diffslam.experiments.common.paths import VARIANTS, run_dir
from diffslam.experiments.dslr.config import DSLRParams, NavigationParams, RemovalParams
from diffslam.experiments.dslr.evaluation import translate_with_mask
from diffslam.experiments.dslr.frame_icp import frame_icp_poses
from diffslam.experiments.dslr.kiss_icp import kiss_icp_poses
from diffslam.experiments.dslr.odometry_pool import OdometryPool
from diffslam.experiments.dslr.pipeline import load_translator
from diffslam.experiments.dslr.removal import METHODS, RemovalFailed, remove_dynamic
from diffslam.experiments.dslr.tables import TABLE3
from diffslam.experiments.range_images.config import PreprocessParams
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, real_returns, to_polar
from diffslam.metrics.references import oracle_delete, oracle_fill
from diffslam.metrics.trajectory import trajectory_report, write_kitti_poses
from diffslam.results.records import RECORD_COLUMNS, write_results
from diffslam.train import resolve_device
from diffslam.workers import pinned_workers

log = logging.getLogger(__name__)
SCAN_REFERENCES = ("dynamic_input", "true_static")
REFERENCES = (*SCAN_REFERENCES, "oracle_fill", "oracle_delete", *METHODS)
ODOMETRIES = {"frame_icp": frame_icp_poses, "kiss_icp": kiss_icp_poses}
"""Table 3's odometries, the primary one first."""
PRIMARY = "frame_icp"
METRICS = {"ate": "ate_rmse_m", "rpe_trans": "rpe_trans_rmse_m", "rpe_rot": "rpe_rot_rmse_deg"}
"""The primary odometry's record metrics and their keys in the trajectory report; KISS-ICP's carry `kiss_`."""


def metric_name(odometry: str, metric: str) -> str:
    """The record metric of `metric` (a key of METRICS) measured with `odometry`."""
    return metric if odometry == PRIMARY else f"kiss_{metric}"


def trajectory_folder(run_folder: Path, odometry: str) -> Path:
    """Where `odometry`'s trajectories of a run go: the run's folder itself for the primary one."""
    return run_folder if odometry == PRIMARY else run_folder / odometry


def save_trajectory(path: Path, poses: np.ndarray) -> None:
    """Write a KITTI pose file atomically."""
    with atomic_path(path) as tmp:
        write_kitti_poses(tmp, poses)


def relative_to_first(poses: np.ndarray) -> np.ndarray:
    """(T, 4, 4) poses expressed in the first pose's frame (the first becomes the identity)."""
    return np.linalg.inv(poses[0]) @ poses


def trajectory_errors(poses: np.ndarray, truth: np.ndarray, nav) -> dict:
    """evo's trajectory report of `poses` against `truth`. When the estimate is degenerate for Umeyama
    alignment (the odometry stood still: all positions collinear or equal), origin alignment is used instead and
    the report's `align` says so."""
    try:
        return trajectory_report(poses, truth, nav.align, nav.rpe_delta)
    except DataError as err:
        log.warning("trajectory alignment '%s' impossible (%s); aligning at the origin", nav.align, err)
        return trajectory_report(poses, truth, "origin", nav.rpe_delta)


def navigation_points(polar: torch.Tensor, returns: torch.Tensor | np.ndarray, layout: RangeLayout) -> np.ndarray:
    """(T, 2, h, w) normalised polar images and their (T, h, w) bool pixels of real returns (module docstring)
    -> (T, h, w, 3) float64 metres, the origin (no point) at every other pixel and where the image holds no
    return."""
    xyz = layout.to_xyz(polar.cpu()).double().numpy()
    keep = torch.as_tensor(returns).cpu().numpy() & (polar[:, 0] > 0).cpu().numpy()
    xyz[~keep] = 0.0
    return xyz


def navigate_dslr(nav: NavigationParams, dslr: DSLRParams, pre: PreprocessParams, runtime: RuntimeParams,
                  root: str | Path, models_root: str | Path,
                  trajectories_root: str | Path) -> tuple[pd.DataFrame, dict]:
    """Per-seed records of Table 3 and the full trajectory reports (metrics JSON: `{odometry: {dataset: {run:
    {variant: report}}}}`) of every run of `nav.runs` and variant, from the runs
    `<models_root>/<dataset>/<variant>/seed<k>/` (e.g. models/dslr); KITTI-format trajectories under
    `trajectories_root`. The data lie under `root` (`data.root`), preprocessed by `pre` (`range_images.preprocess`);
    `dslr` gives the datasets, seeds and removal methods, `runtime` the device and workers. The odometry sequences
    of all runs share the cores (`OdometryPool`); the records come out in the same order, and with the same values,
    as one after the other."""
    device = resolve_device(runtime)
    failed: dict = {}
    runs = []
    with OdometryPool(pinned_workers(runtime)) as pool:
        for dataset, names in nav.runs.items():
            if dataset not in dslr.datasets:
                raise DataError(f"navigation.runs: dataset '{dataset}' is not among dslr.datasets {dslr.datasets}")
            bench = open_set(root, dataset)
            models = {(v, s): load_translator(run_dir(Path(models_root) / dataset, v, s), device)
                      for v in VARIANTS for s in dslr.seeds}
            for run in names:
                runs.append(_submit_run(pool, bench, dataset, run, models, nav, pre, dslr.removal, failed))
        rows, reports = [], {}
        for dataset, run, truth, pending in runs:
            rows += _finish_run(dataset, run, truth, {k: f.result() for k, f in pending.items()},
                                Path(trajectories_root) / dataset / run, nav, failed, reports)
    if failed:
        reports["failed"] = failed
    return pd.DataFrame(rows, columns=RECORD_COLUMNS), reports


def _submit_run(pool: OdometryPool, bench, dataset: str, run: str, models: dict, nav: NavigationParams,
                pre: PreprocessParams, removal: RemovalParams, failed: dict):
    """Start both odometries on every scan set of one run: the references, then each (variant, seed)
    translation. Returns (dataset, run, (n, 4, 4) ground truth relative to its first pose,
    {(odometry, name, seed): future poses})."""
    crop = pre.crop[dataset]
    seq = bench.load(run)
    n = min(nav.max_frames, len(seq))
    truth = seq.poses[:n]
    if not np.isfinite(truth).all():
        raise DataError(f"{dataset} run {run}: ground-truth poses hold NaN (no poses in the source)")
    where = f"{dataset}/{run}"
    scale = planar_maximum(seq.static[:n], pre)
    layout = RangeLayout.from_sensor(bench.projection, crop, scale)
    returns = {name: torch.from_numpy(real_returns(scans, crop, pre, where))
               for name, scans in (("dynamic_input", seq.dynamic[:n]), ("true_static", seq.static[:n]))}
    polars = {name: torch.from_numpy(to_polar(scans, crop, pre, scale, where))
              for name, scans in (("dynamic_input", seq.dynamic[:n]), ("true_static", seq.static[:n]))}
    pending: dict = {}

    def submit(name: str, seed: int, points: np.ndarray) -> None:
        for odometry, poses_of in ODOMETRIES.items():
            params = getattr(nav, odometry)
            pending[(odometry, name, seed)] = pool.submit(poses_of, points, params, f"{run} {name} {odometry}")

    for name in SCAN_REFERENCES:
        submit(name, 0, navigation_points(polars[name], returns[name], layout))
    region = torch.from_numpy(np.ascontiguousarray(
        seq.labels[:n, crop.row_start:crop.row_stop, :: crop.column_step] == DYNAMIC))
    removal_poses = pending[(nav.removal_poses, "dynamic_input", 0)].result()
    for name, polar, kept in _reference_scans(polars, returns, region, layout, removal_poses, nav, removal, where,
                                              failed):
        submit(name, 0, navigation_points(polar, kept, layout))
    for (variant, seed), (model, meta) in models.items():
        model_layout = RangeLayout.from_sensor(bench.projection, crop, meta["scale_m"])
        dynamic = torch.from_numpy(to_polar(seq.dynamic[:n], crop, pre, meta["scale_m"]))
        out, rewritten = translate_with_mask(model, dynamic)
        submit(variant, seed, navigation_points(out, returns["dynamic_input"] | rewritten, model_layout))
    return dataset, run, relative_to_first(truth), pending


def _finish_run(dataset: str, run: str, truth: np.ndarray, trajectories: dict, folder: Path, nav,
                failed: dict, reports: dict) -> list[tuple]:
    """Save one run's trajectories (KITTI files under `folder`), put their reports in
    `reports[odometry][dataset][run]` and return its records (NaN rows for the removal methods that failed)."""
    save_trajectory(folder / "ground_truth.txt", truth)
    rows = [("table3", dataset, run, metric_name(odometry, metric), name, 0, float("nan"))
            for name in failed.get(f"{dataset}/{run}", {}) for odometry in ODOMETRIES for metric in METRICS]
    for (odometry, variant, seed), poses in trajectories.items():
        label = variant if variant in REFERENCES else f"{variant}_seed{seed}"
        save_trajectory(trajectory_folder(folder, odometry) / f"{label}.txt", poses)
        report = trajectory_errors(poses, truth, nav)
        reports.setdefault(odometry, {}).setdefault(dataset, {}).setdefault(run, {})[label] = report
        rows += [("table3", dataset, run, metric_name(odometry, metric), variant, seed, float(report[key]))
                 for metric, key in METRICS.items()]
    for odometry in ODOMETRIES:
        log.info("navigation %s run %s, %s: ATE %s", dataset, run, odometry,
                 {k: round(v["ate_rmse_m"], 3) for k, v in reports[odometry][dataset][run].items()})
    return rows


def _reference_scans(polars: dict, returns: dict, region: torch.Tensor, layout: RangeLayout,
                     dynamic_poses: np.ndarray, nav: NavigationParams, removal: RemovalParams, where: str,
                     failed: dict):
    """(name, (T, 2, h, w) polar scans, (T, h, w) bool real returns) of the oracles and removal methods on one run:
    `polars` and `returns` hold its `dynamic_input` and `true_static` images and real returns, `region` (T, h, w)
    its dynamic pixels, `dynamic_poses` the `navigation.removal_poses` odometry's poses on `dynamic_input`; `nav`
    and `removal` (`dslr.removal`) configure the removal methods. A method that fails is left out and its reason
    recorded in `failed[where]`."""
    dynamic, static = polars["dynamic_input"], polars["true_static"]
    own = returns["dynamic_input"]
    yield "oracle_fill", oracle_fill(dynamic, static, region), torch.where(region, returns["true_static"], own)
    yield "oracle_delete", oracle_delete(dynamic, region), own & ~region
    points = layout.to_xyz(dynamic).double().numpy()
    for method in METHODS:
        try:
            labels = remove_dynamic(method, points, own.numpy(), layout.projection, nav, removal, poses=dynamic_poses)
        except RemovalFailed as err:
            log.warning("navigation %s: %s failed: %s", where, method, err)
            failed.setdefault(where, {})[method] = str(err)
            continue
        labels = torch.from_numpy(labels)
        yield method, oracle_delete(dynamic, labels), own & ~labels


def write_navigation_table(records: pd.DataFrame, tables_root: str | Path,
                           records_root: str | Path) -> pd.DataFrame:
    """tables/table3_dslr_slam.csv and its per-seed records."""
    stem = TABLE3.stem
    return write_results(records, Path(tables_root) / f"{stem}.csv", Path(records_root) / f"{stem}.csv", (TABLE3,))
