"""Commands for odometry on the user's own scans: register, odometry, traj-metrics, chamfer.

Scans are read by `diffslam.data.scan_io` (.bin KITTI float32 x, y, z, reflectance; .npy (N, >=3); .ply;
.pcd); points that are all zeros (no return) are dropped. Parameters come from the `slam` section of
the parameter file when it exists (defaults otherwise).
"""

from __future__ import annotations

import json
import logging
import warnings
from pathlib import Path
from typing import Annotated

import numpy as np
import torch
import typer
from tqdm import tqdm

from diffslam.atomic import atomic_path
from diffslam.cli.application import app
from diffslam.config import DEFAULT_PARAMS
from diffslam.config.slam import SlamParams
from diffslam.data.scan_io import FORMATS, read_scan
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.catalogue import load_params
from diffslam.inputs import refuse_inputs
from diffslam.metrics.chamfer import chamfer_distance
from diffslam.metrics.trajectory import (
    MAX_TIME_DIFF_S,
    associate,
    read_poses,
    read_tum,
    rigid_poses,
    trajectory_report,
    write_kitti_poses,
)
from diffslam.slam.icp import icp
from diffslam.slam.odometry import odometry_sequence

log = logging.getLogger(__name__)
ParamsOpt = Annotated[Path | None, typer.Option(
    "--params", "-p", help="parameter file (its `slam` section); default: params.yaml when present, else the defaults")]
VoxelOpt = Annotated[float, typer.Option("--voxel", help="voxel size in metres to downsample scans with (0: none)")]


def _slam_params(path: Path | None) -> SlamParams:
    """The `slam` section of `path`; without `--params`, of params.yaml when present, else the defaults. A
    parameter file that was named must exist (a typo would otherwise run silently with the defaults)."""
    if path is None:
        return load_params(DEFAULT_PARAMS).slam if DEFAULT_PARAMS.is_file() else SlamParams()
    return load_params(path).slam


MIN_CORRESPONDENCES = 6
"""Fewest correspondences that constrain all six degrees of freedom of a point-to-plane registration."""
MIN_SPREAD = 1e-6
"""Smallest spread (metres, RMS about the centroid) of a scan along its second principal axis for registration:
points all at one place or on one line fix no rotation about that line, and ICP returned the identity."""


def _check_spread(points: np.ndarray, path: Path) -> np.ndarray:
    """`points` when they span at least a plane; `DataError` naming the file when they lie at one point or on a
    line (the registration would be meaningless)."""
    centred = points - points.mean(0)
    spread = np.linalg.svd(centred, compute_uv=False) / np.sqrt(len(points))
    if spread[0] < MIN_SPREAD:
        raise DataError(f"{path}: its {len(points)} points are all at one place: no transform can be registered")
    if spread[1] < MIN_SPREAD * max(1.0, spread[0]):
        raise DataError(f"{path}: its {len(points)} points lie on one line: a rotation about it cannot be "
                        "registered")
    return points


MAX_VOXELS_PER_AXIS = 2**20
"""Open3D indexes voxels with int32 per axis; a voxel this much smaller than the scan's extent is refused."""


def _check_voxel(voxel: float) -> float:
    """`--voxel` as given; `ParamsError` unless it is a finite number >= 0."""
    if not np.isfinite(voxel) or voxel < 0:
        raise ParamsError(f"--voxel: must be a finite size in metres >= 0 (0: no downsampling), got {voxel}")
    return voxel


def _read_scan(path: Path, voxel: float = 0.0, min_points: int = 6) -> np.ndarray:
    """(N, 3) float64 points of a scan file (`diffslam.data.scan_io`), all-zero points dropped, optionally
    voxel-downsampled; `DataError` naming the file when missing, malformed or too small."""
    points = read_scan(path)[:, :3].astype(np.float64)
    points = points[np.abs(points).sum(1) > 0]
    if _check_voxel(voxel) > 0 and len(points):
        extent = float(np.ptp(points, axis=0).max())
        if extent / voxel > MAX_VOXELS_PER_AXIS:
            raise ParamsError(f"--voxel {voxel:g} is too small for {path}: its extent of {extent:.3g} m would span "
                              f"more than {MAX_VOXELS_PER_AXIS} voxels")
        import open3d as o3d  # here, not at the top: every `diffslam` command (each DVC stage) would pay its import

        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        points = np.asarray(cloud.voxel_down_sample(voxel).points)
    if len(points) < min_points:
        raise DataError(f"{path}: {len(points)} points with a return; at least {min_points} are needed")
    return points


def _read_transform(path: Path) -> np.ndarray:
    """A rigid 4 x 4 transform from a text (16 or 12 numbers) or .npy file; `DataError` naming the file when
    it is unreadable, of another size, not finite or not rigid (see `diffslam.metrics.trajectory.rigid_poses`)."""
    if not path.is_file():
        raise DataError(f"{path}: no such transform file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # numpy's "input contained no data": refused below
            values = np.load(path, allow_pickle=False) if path.suffix == ".npy" else np.loadtxt(path, ndmin=1)
        values = np.asarray(values, dtype=np.float64).reshape(-1)
    except (ValueError, TypeError, OSError, EOFError, UnicodeDecodeError) as err:
        raise DataError(f"{path}: not a readable transform: {err}") from None
    if values.size not in (12, 16):
        raise DataError(f"{path}: expected 12 or 16 numbers (a 3 x 4 or 4 x 4 transform), got {values.size}")
    if not np.isfinite(values).all():
        raise DataError(f"{path}: the transform holds NaN or inf")
    rows = values.reshape(-1, 4)
    return rigid_poses(np.vstack((rows, [0, 0, 0, 1]))[None] if len(rows) == 3 else rows[None], str(path),
                       ["transform"])[0]


def _tensor(points: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(points, dtype=np.float32))


@app.command("register")
def register(
    source: Annotated[Path, typer.Argument(help="scan to move")],
    target: Annotated[Path, typer.Argument(help="scan whose frame the result maps into")],
    init: Annotated[Path | None, typer.Option("--init", help="initial 4 x 4 transform (text or .npy)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON with iterations and final error")] = False,
    voxel: VoxelOpt = 0.0,
    params: ParamsOpt = None,
) -> None:
    """Print the 4 x 4 transform that maps SOURCE into TARGET's frame (point-to-plane soft-LM ICP). Scans whose
    points lie at one place or on one line are refused (no transform is defined)."""
    config = _slam_params(params).icp
    src, tgt = (_tensor(_check_spread(_read_scan(path, voxel), path)) for path in (source, target))
    guess = None if init is None else torch.from_numpy(_read_transform(init)).float()[None]
    with torch.no_grad():
        result = icp(src[None], tgt[None], init=guess, config=config)
    T = result.transform[0].double().numpy()
    found = float(result.correspondences[0])
    if found < MIN_CORRESPONDENCES:
        raise DataError(f"{source} -> {target}: {found:g} correspondences within the ICP's reach (at least "
                        f"{MIN_CORRESPONDENCES} are needed): the scans do not overlap; give --init near the answer")
    if as_json:
        typer.echo(json.dumps({"transform": T.tolist(), "iterations": result.iterations,
                               "error_m2": float(result.error[0]),
                               "correspondences": float(result.correspondences[0])}, indent=2))
    else:
        typer.echo("\n".join(" ".join(f"{v: .9f}" for v in row) for row in T))


@app.command("odometry")
def odometry_command(
    scans_dir: Annotated[Path, typer.Argument(help="folder of scans, registered in name order")],
    out: Annotated[Path, typer.Option("--out", "-o", help="KITTI-format poses file to write")],
    voxel: VoxelOpt = 0.0,
    params: ParamsOpt = None,
) -> None:
    """Write the KITTI-format poses of the scans in SCANS_DIR (first pose identity)."""
    if out.is_dir():
        raise ParamsError(f"--out {out}: is a folder; give the path of the poses file to write")
    if not scans_dir.is_dir():
        raise DataError(f"{scans_dir}: no such folder of scans")
    files = sorted(p for p in scans_dir.iterdir() if p.suffix.lower() in FORMATS)
    if len(files) < 2:
        raise DataError(f"{scans_dir}: {len(files)} scan files ({', '.join(FORMATS)}); odometry needs 2")
    refuse_inputs({"--out": out}, [*files, *([params] if params else [])])
    config = _slam_params(params).icp
    with tqdm(files, desc="odometry", unit="scan") as bar:  # closed before an error is printed
        scans = (_tensor(_check_spread(_read_scan(f, voxel), f)) for f in bar)
        poses = np.stack([p.double().numpy() for p in odometry_sequence(scans, config=config)])
    with atomic_path(out) as tmp:
        write_kitti_poses(tmp, poses)
    log.info("wrote %d poses to %s", len(poses), out)
    typer.echo(f"wrote {len(poses)} poses to {out}")


@app.command("traj-metrics")
def traj_metrics(
    est: Annotated[Path, typer.Argument(help="estimated trajectory")],
    ref: Annotated[Path, typer.Argument(help="reference trajectory (kitti: as many poses; tum: paired by time)")],
    fmt: Annotated[str, typer.Option("--format", help="kitti | tum")] = "kitti",
    align: Annotated[str, typer.Option("--align", help="se3 | sim3 | origin | none")] = "se3",
    delta: Annotated[int, typer.Option("--delta", help="RPE pair distance in frames")] = 1,
    max_diff: Annotated[float, typer.Option("--max-diff", help="tum: largest timestamp difference (s) of poses "
                                            "paired by time")] = MAX_TIME_DIFF_S,
) -> None:
    """Print ATE and RPE (evo's definitions) as JSON: ate_rmse_m, rpe_trans_rmse_m, rpe_rot_rmse_deg, ..."""
    if fmt not in ("kitti", "tum"):
        raise DataError(f"--format: unknown trajectory format '{fmt}' (kitti, tum)")
    if align not in ("se3", "sim3", "origin", "none"):
        raise DataError(f"--align: unknown alignment '{align}' (se3, sim3, origin, none)")
    names = (str(est), str(ref))
    if fmt == "tum":  # paired by timestamp, as evo does
        (t_est, p_est), (t_ref, p_ref) = read_tum(est), read_tum(ref)
        i_est, i_ref = associate(t_est, t_ref, names, max_diff)
        report = trajectory_report(p_est[i_est], p_ref[i_ref], align, delta, names)
        report["max_time_diff_s"] = max_diff
    else:
        report = trajectory_report(read_poses(est, fmt), read_poses(ref, fmt), align, delta, names)
    typer.echo(json.dumps(report, indent=2))


@app.command("chamfer")
def chamfer(
    a: Annotated[Path, typer.Argument(help="first cloud")],
    b: Annotated[Path, typer.Argument(help="second cloud")],
    variant: Annotated[str, typer.Option("--variant", help="dslr (sum of squared NN distances) | mean")] = "dslr",
) -> None:
    """Print the Chamfer distance between two clouds (squared metres)."""
    if variant not in ("dslr", "mean"):
        raise DataError(f"--variant: unknown Chamfer variant '{variant}' (dslr, mean)")
    pa = torch.from_numpy(_read_scan(a, min_points=1))[None]
    pb = torch.from_numpy(_read_scan(b, min_points=1))[None]
    typer.echo(f"{float(chamfer_distance(pa, pb, variant)[0]):.9g}")
