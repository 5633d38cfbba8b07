"""Realism figures of a prepared set: label shares of the returns, how much of the static scene the actors
hide, how much of the range-image models' input is dynamic and how much of that moves with the ego (what
makes the dynamic objects harm odometry), how far and how much the sequences drive and turn, and how far
from a plane the ground is in the sensor frame (what makes GndNet's task a real one)."""

from __future__ import annotations

import numpy as np

from diffslam.data.benchmark import NPZ_ERRORS, BenchmarkSet
from diffslam.data.frame import DYNAMIC, GROUND, STATIC
from diffslam.data.grid import GridSpec
from diffslam.errors import DataError

ELEVATION_HALF_M = 20.0
"""The ground figures use the cells within this many metres (in x and in y) of the sensor: GndNet's grid here."""
ELEVATION_KEYS = ("elevation_std_m", "elevation_plane_rms_m", "elevation_constant_rms_m")
CO_MOVING_MPS = 2.0
"""An actor whose speed relative to the ego is below this (m/s) moves with it: it looks static to the sensor."""
INPUT_KEYS = ("dynamic_pixel_share", "co_moving_share")


def input_pixel_figures(labels: np.ndarray, rel_speed: np.ndarray | None, crop) -> dict[str, float]:
    """Over the model-input pixels (`crop`: rows `row_start:row_stop`, every `column_step`-th column) of
    (T, H, W) labels: `dynamic_pixel_share`, the median over frames of the share of input pixels that are
    DYNAMIC, and `co_moving_share`, the share of those dynamic pixels (all frames pooled) whose actor moves at
    under CO_MOVING_MPS relative to the ego, from `rel_speed` (T, H, W) m/s (NaN when unknown)."""
    keep = (slice(None), slice(crop.row_start, crop.row_stop), slice(None, None, crop.column_step))
    dynamic = labels[keep] == DYNAMIC
    if not dynamic.size:
        return dict.fromkeys(INPUT_KEYS, float("nan"))
    share = dynamic.reshape(len(dynamic), -1).mean(axis=1)
    co_moving = float("nan")
    if rel_speed is not None and dynamic.any():
        co_moving = float((dynamic & (rel_speed[keep].astype(np.float32) < CO_MOVING_MPS)).sum() / dynamic.sum())
    return {"dynamic_pixel_share": float(np.median(share)), "co_moving_share": co_moving}


def trajectory_figures(poses: np.ndarray, rate_hz: float) -> dict[str, float]:
    """Path length (m), mean speed (m/s), summed absolute heading change (deg) and the spread of pitch and roll
    (deg, std over frames) of a (T, 4, 4) trajectory; NaN when the poses are unknown."""
    if not np.isfinite(poses).all() or len(poses) < 2:
        return {k: float("nan") for k in ("length_m", "speed_mps", "turning_deg", "pitch_std_deg", "roll_std_deg")}
    steps = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    yaw = np.unwrap(np.arctan2(poses[:, 1, 0], poses[:, 0, 0]))
    pitch = -np.arcsin(np.clip(poses[:, 2, 0], -1, 1))
    roll = np.arctan2(poses[:, 2, 1], poses[:, 2, 2])
    return {"length_m": float(steps.sum()), "speed_mps": float(steps.mean() * rate_hz),
            "turning_deg": float(np.degrees(np.abs(np.diff(yaw)).sum())),
            "pitch_std_deg": float(np.degrees(pitch.std())), "roll_std_deg": float(np.degrees(roll.std()))}


def central_cells(grid: GridSpec, half_m: float = ELEVATION_HALF_M) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mask (nx, ny) bool, x (nx, ny), y (nx, ny)): the cells whose centres lie within `half_m` of the sensor."""
    xc, yc = grid.centres()
    x, y = np.meshgrid(xc, yc, indexing="ij")
    return (np.abs(x) < half_m) & (np.abs(y) < half_m), x, y


def elevation_figures(elevation: np.ndarray, grid: GridSpec, constant: np.ndarray | None = None) -> dict[str, float]:
    """How far from flat the ground is, over the central cells of (T, nx, ny) sensor-frame elevations (m, NaN
    unknown): `elevation_std_m` the mean over frames of its spread (std over cells), `elevation_plane_rms_m`
    the RMS about each frame's least-squares plane (what no plane fit can capture), and
    `elevation_constant_rms_m` the RMS about `constant` (nx, ny), the set's mean map (a constant predictor's
    error); NaN where not computable."""
    mask, x, y = central_cells(grid)
    out = dict.fromkeys(ELEVATION_KEYS, float("nan"))
    z = elevation[:, mask].astype(np.float64)
    known = np.isfinite(z)
    if not known.any():
        return out
    out["elevation_std_m"] = float(np.nanmean([f[k].std() for f, k in zip(z, known, strict=True) if k.any()]))
    design = np.stack((x[mask], y[mask], np.ones(mask.sum())), axis=1)
    residuals = []
    for f, k in zip(z, known, strict=True):
        if k.sum() >= 3:
            coef, *_ = np.linalg.lstsq(design[k], f[k], rcond=None)
            residuals.append(f[k] - design[k] @ coef)
    if residuals:
        out["elevation_plane_rms_m"] = float(np.sqrt(np.mean(np.concatenate(residuals) ** 2)))
    if constant is not None:
        out["elevation_constant_rms_m"] = float(np.sqrt(np.nanmean((z - constant[mask]) ** 2)))
    return out


def sequence_figures(arrays: dict[str, np.ndarray], rate_hz: float, grid: GridSpec | None = None,
                     constant: np.ndarray | None = None, crop=None) -> dict[str, float]:
    """Figures of one sequence's stored arrays (see `BenchmarkSet.load_arrays`); the ground figures
    (`elevation_figures`) where `grid` is given, the input-pixel figures (`input_pixel_figures`) where the
    models' `crop` is."""
    labels, dyn, sta = arrays["labels"], arrays["dyn_range"] > 0, arrays["sta_range"] > 0
    returns = max(int(dyn.sum()), 1)
    hidden = (labels == DYNAMIC) & sta
    hidden_share = hidden.sum(axis=(1, 2)) / np.maximum(sta.sum(axis=(1, 2)), 1)
    return {
        "frames": int(len(labels)),
        "returns_per_frame": float(dyn.sum() / len(labels)),
        "valid_share": float(dyn.mean()),
        "ground_share": float((labels == GROUND).sum() / returns),
        "static_share": float((labels == STATIC).sum() / returns),
        "dynamic_share": float((labels == DYNAMIC).sum() / returns),
        "hidden_static_share_mean": float(hidden_share.mean()),
        "hidden_static_share_median": float(np.median(hidden_share)),
        **trajectory_figures(arrays["poses"], rate_hz),
        **(elevation_figures(arrays["elevation"], grid, constant) if grid is not None else {}),
        **(input_pixel_figures(labels, arrays.get("dyn_rel_speed"), crop) if crop is not None else {}),
    }


def mean_elevation(bset: BenchmarkSet) -> np.ndarray:
    """(nx, ny) the mean elevation of each cell over every frame of the set (NaN where never known)."""
    total, count = 0.0, 0.0
    for name in bset.frames:
        file = bset.path / f"{name}.npz"
        try:
            with np.load(file, allow_pickle=False) as arrays:
                e = arrays["elevation"].astype(np.float64)
        except NPZ_ERRORS as err:
            raise DataError(f"{file}: cannot read sequence ({type(err).__name__}: {err})") from None
        total = total + np.nansum(e, axis=0)
        count = count + np.isfinite(e).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def set_figures(bset: BenchmarkSet, crop=None) -> dict[str, dict[str, float]]:
    """{sequence name: figures} for every sequence of the set; the constant map of the ground figures is the
    set's mean elevation (`mean_elevation`); the input-pixel figures where the models' `crop` is given."""
    rate = float(bset.meta.get("rate_hz", 10.0))
    constant = mean_elevation(bset)
    return {name: sequence_figures(bset.load_arrays(name), rate, bset.grid, constant, crop) for name in bset.frames}


def test_frame_figures(bset: BenchmarkSet, crop) -> dict[str, float]:
    """`input_pixel_figures` over every frame of the set's test split pooled (empty when it has none)."""
    names = bset.splits.get("test", [])
    if not names:
        return {}
    arrays = [bset.load_arrays(name) for name in names]
    speeds = [a.get("dyn_rel_speed") for a in arrays]
    speed = np.concatenate(speeds) if all(v is not None for v in speeds) else None
    return input_pixel_figures(np.concatenate([a["labels"] for a in arrays]), speed, crop)


def summarise(per_sequence: dict[str, dict[str, float]]) -> dict[str, float]:
    """Frame-weighted means of the shares and of the ground figures over a set's sequences (RMS figures
    combined as RMS), and the total number of frames."""
    frames = np.array([f["frames"] for f in per_sequence.values()], float)
    out = {"sequences": len(per_sequence), "frames": int(frames.sum())}
    for key in ("ground_share", "static_share", "dynamic_share", "hidden_static_share_mean", "returns_per_frame"):
        out[key] = float(np.average([f[key] for f in per_sequence.values()], weights=frames))
    for key in ELEVATION_KEYS:
        values = np.array([f.get(key, np.nan) for f in per_sequence.values()], float)
        ok = np.isfinite(values)
        if ok.any():
            squared = key.endswith("rms_m")
            mean = np.average(values[ok] ** 2 if squared else values[ok], weights=frames[ok])
            out[key] = float(np.sqrt(mean) if squared else mean)
    return out | runtime_figures()


def runtime_figures() -> dict[str, object]:
    """The CPU pin the set was made under (`diffslam.cpu_pin`): the declared level (`cpu_isa`: avx2, or native
    when unpinned), the threads, numpy's dispatched SIMD group and OpenBLAS's kernel family, so that the
    figures and DVC's record of them say at what level the bits were made."""
    from diffslam.cpu_pin import dispatch_report

    return dispatch_report(with_torch=False)
