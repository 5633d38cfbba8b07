"""The SLAM branch on a model's outputs, for the table reports: the figure and the sentence on the accuracy targets.

Both read the JSON that `diffslam evaluate slam-branch` writes (`check.slam_branch_check`): per model the
trajectories (truth, the SLAM branch's odometry on the targets and on the outputs, (T, 3) positions in metres
in the first scan's frame), the per-step errors and their medians, and the targets. Nothing here runs a model
or the odometry.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from diffslam.errors import DataError

LABELS = {"gndnet": "GndNet", "dslr": "DSLR", "ae": "AE_lidar"}
"""How the reports name each model."""
OUTPUT_WORDS = {"gndnet": "predicted non-ground points", "dslr": "translations", "ae": "reconstructions"}
"""What each model's outputs are, in the reports' sentences."""
STYLES = {"truth": {"color": "k", "ls": "--", "lw": 1.5, "label": "truth"},
          "target": {"color": "tab:blue", "lw": 1.2, "marker": ".", "label": "SLAM branch on targets"},
          "output": {"color": "tab:orange", "lw": 1.2, "marker": ".", "label": "SLAM branch on outputs"}}


def load_slam_branch(path: str | Path) -> dict:
    """The check's JSON; a `DataError` naming the file when it cannot be read or holds no models."""
    try:
        result = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise DataError(f"{path}: cannot read the SLAM-branch check: {err}") from None
    if not isinstance(result, dict) or not isinstance(result.get("models"), dict) or "targets" not in result:
        raise DataError(f"{path}: not a SLAM-branch check (needs 'models' and 'targets')")
    return result


def _entry(result: dict, model: str) -> dict:
    if model not in result["models"]:
        raise DataError(f"the SLAM-branch check holds no model '{model}' (has {sorted(result['models'])})")
    return result["models"][model]


def _array(values: list) -> np.ndarray:
    """JSON numbers (null for non-finite) -> float array with NaN."""
    return np.array([np.nan if v is None else v for v in values], dtype=float) if values else np.zeros(0)


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.1f} %"


def _degrees(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f}°"


def plot_slam_branch(result: dict, model: str) -> plt.Figure:
    """Three panels for `model` of a check `result`: the top-down (x, y) trajectories of the truth and of the
    SLAM branch on the targets and on the outputs (same start), then each step's length error (%) and heading
    error (deg) on both, with the targets as lines; titled with the medians."""
    entry, targets = _entry(result, model), result["targets"]
    fig, (ax, ax_len, ax_yaw) = plt.subplots(1, 3, figsize=(13.0, 4.0),
                                             gridspec_kw={"width_ratios": [1.3, 1.0, 1.0]})
    ax.plot(0.0, 0.0, "ko", ms=6)
    for kind in ("truth", "target", "output"):
        xyz = np.array([[np.nan if v is None else v for v in row] for row in entry["trajectories"][kind]],
                       dtype=float).reshape(-1, 3)
        ax.plot(xyz[:, 0], xyz[:, 1], **STYLES[kind])
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{LABELS.get(model, model)}: {entry['dataset']} sequence {entry['sequence']}, "
                 f"{entry['frames']} scans\n(top-down, the first scan's frame)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    for panel, key, scale, target, unit, name in ((ax_len, "length", 100.0, targets["length"], "%", "length error"),
                                                  (ax_yaw, "heading_deg", 1.0, targets["heading_deg"], "deg",
                                                   "heading error")):
        for kind in ("target", "output"):
            values = scale * _array(entry["steps"][kind][key])
            style = {k: v for k, v in STYLES[kind].items() if k != "label"}
            panel.plot(np.arange(1, len(values) + 1), values, label=kind + "s", **style)
        panel.axhline(scale * target, color="tab:red", ls=":", lw=1, label=f"target {scale * target:g} {unit}")
        med = entry["median"]
        shown = _percent if key == "length" else _degrees
        panel.set_title(f"{name} per step\nmedian: outputs {shown(med['output'][key])}, "
                        f"targets {shown(med['target'][key])}", fontsize=9)
        panel.set_xlabel("step")
        panel.set_ylabel(f"{name} ({unit})")
        panel.legend(fontsize=7)
        panel.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def slam_branch_sentence(result: dict, model: str) -> str:
    """The accuracy-target statement for `model`: the medians on its outputs against the targets (met or not met, from
    the numbers), and on its targets for comparison."""
    entry, targets = _entry(result, model), result["targets"]
    med = entry["median"]

    def verdict(value: float | None, target: float) -> str:
        return "not measured" if value is None else ("met" if value <= target else "not met")

    out, tgt = med["output"], med["target"]
    scans = "SLAM scans" if entry.get("frame_step", 1) > 1 else "scans"
    return (f"On the first {entry['frames']} {scans} of test sequence {entry['sequence']} ({entry['dataset']}), "
            f"the SLAM branch's odometry on {LABELS.get(model, model)}'s {OUTPUT_WORDS.get(model, 'outputs')} "
            f"has a median step-length error of {_percent(out['length'])} (target ≤ "
            f"{100 * targets['length']:g} %: {verdict(out['length'], targets['length'])}) and a median heading "
            f"error of {_degrees(out['heading_deg'])} (target ≤ {targets['heading_deg']:g}°: "
            f"{verdict(out['heading_deg'], targets['heading_deg'])}); on the targets it has "
            f"{_percent(tgt['length'])} and {_degrees(tgt['heading_deg'])}.")
