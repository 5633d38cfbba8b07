"""Realism figures of a prepared set: label shares of the returns, how much of the static scene the actors
hide, and how far and how much the sequences drive and turn."""

from __future__ import annotations

import numpy as np

from diffslam.data.benchmark import BenchmarkSet
from diffslam.data.frame import DYNAMIC, GROUND, STATIC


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


def sequence_figures(arrays: dict[str, np.ndarray], rate_hz: float) -> dict[str, float]:
    """Figures of one sequence's stored arrays (see `BenchmarkSet.load_arrays`)."""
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
    }


def set_figures(bset: BenchmarkSet) -> dict[str, dict[str, float]]:
    """{sequence name: figures} for every sequence of the set."""
    rate = float(bset.meta.get("rate_hz", 10.0))
    return {name: sequence_figures(bset.load_arrays(name), rate) for name in bset.frames}


def summarise(per_sequence: dict[str, dict[str, float]]) -> dict[str, float]:
    """Frame-weighted means of the shares over a set's sequences, and the total number of frames."""
    frames = np.array([f["frames"] for f in per_sequence.values()], float)
    out = {"sequences": len(per_sequence), "frames": int(frames.sum())}
    for key in ("ground_share", "static_share", "dynamic_share", "hidden_static_share_mean", "returns_per_frame"):
        out[key] = float(np.average([f[key] for f in per_sequence.values()], weights=frames))
    return out
