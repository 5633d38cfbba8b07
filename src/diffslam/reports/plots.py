"""Figures in the paper's style, drawn from result files: training curves, trajectories, elevation maps, range images.

Every function takes arrays or data frames already read (`diffslam.reports.load`, `diffslam.results.records`)
and returns a matplotlib Figure; nothing here trains or evaluates.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd


def plot_curves(curves: dict[str, pd.DataFrame], terms: list[str], slam_column: str = "slam_on",
                columns: int = 3) -> plt.Figure:
    """Per-epoch loss terms of one or more runs (label -> curve frame), one panel per term, SLAM epochs shaded.

    Each frame needs an `epoch` column, the `terms` columns it has, and a boolean `slam_column` marking
    the epochs in which the SLAM loss was on (shaded from the first run that has any). A run keeps its
    colour in every panel.
    """
    rows = max(1, -(-len(terms) // columns))
    width = min(columns, max(len(terms), 1))
    fig, axes = plt.subplots(rows, width, figsize=(4.2 * width, 3.0 * rows), squeeze=False)
    panels = axes.ravel()
    colours = {label: f"C{i % 10}" for i, label in enumerate(curves)}
    slam_epochs = next((frame.loc[frame[slam_column].astype(bool), "epoch"] for frame in curves.values()
                        if slam_column in frame and frame[slam_column].astype(bool).any()), None)
    for ax, term in zip(panels, terms, strict=False):
        for label, frame in curves.items():
            if term in frame and frame[term].notna().any():
                ax.plot(frame["epoch"], frame[term], marker=".", color=colours[label], label=label)
        for epoch in [] if slam_epochs is None else slam_epochs:
            ax.axvspan(epoch - 0.5, epoch + 0.5, color="tab:orange", alpha=0.15, lw=0)
        ax.set_title(term)
        ax.set_xlabel("epoch")
        ax.grid(alpha=0.3)
    for ax in panels[len(terms):]:
        ax.set_visible(False)
    handles = [plt.Line2D([], [], color=colours[label], marker=".", label=label) for label in curves]
    title = "shaded: SLAM epochs" if slam_epochs is not None else None
    panels[0].legend(handles=handles, fontsize=7, title=title, title_fontsize=7)
    fig.tight_layout()
    return fig


def plot_trajectories(paths: dict[str, np.ndarray], title: str = "", ax: plt.Axes | None = None,
                      plane: str = "xy") -> plt.Figure:
    """Figure 3 style: (N, 4, 4) poses per label drawn in `plane` (top-down "xy" for z-up poses, "xz" for
    KITTI's camera frame), the first entry taken as ground truth (black, dashed)."""
    fig = ax.figure if ax is not None else plt.figure(figsize=(4.5, 4.5))
    ax = ax or fig.add_subplot(1, 1, 1)
    a, b = ("xyz".index(plane[0]), "xyz".index(plane[1]))
    reference = next(iter(paths.values()))[:, :3, 3]
    for i, (label, poses) in enumerate(paths.items()):
        xyz = poses[:, :3, 3]
        style = {"color": "k", "ls": "--", "lw": 1.5} if i == 0 else {"lw": 1.2}
        ax.plot(xyz[:, a], xyz[:, b], label=label, **style)
    ax.plot(*reference[0, [a, b]], "ko", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return fig


def plot_elevation(true: np.ndarray, predicted: dict[str, np.ndarray], title: str = "") -> plt.Figure:
    """True (H, W) elevation grid in metres beside each predicted one and its error (predicted - true)."""
    n = 1 + 2 * len(predicted)
    fig, axes = plt.subplots(1, n, figsize=(3.0 * n, 3.0), squeeze=False)
    finite = true[np.isfinite(true)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    panels = [("true", true, "terrain", vmin, vmax)]
    for label, grid in predicted.items():
        err = float(np.nanmax(np.abs(grid - true))) or 1.0
        panels += [(label, grid, "terrain", vmin, vmax), (f"{label} - true", grid - true, "RdBu_r", -err, err)]
    for ax, (label, grid, cmap, lo, hi) in zip(axes[0], panels, strict=False):
        im = ax.imshow(grid, cmap=cmap, vmin=lo, vmax=hi, origin="lower")
        ax.set_title(label, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.02, label="m")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_range_images(images: dict[str, np.ndarray], title: str = "") -> plt.Figure:
    """Range images (H, W) stacked top to bottom with one colour scale: e.g. dynamic input, translation, true static."""
    fig, axes = plt.subplots(len(images), 1, figsize=(10, 1.3 * len(images) + 0.6), squeeze=False)
    stacked = np.concatenate([np.ravel(v) for v in images.values()])
    finite = stacked[np.isfinite(stacked)]
    vmax = float(np.percentile(finite, 99)) if finite.size else 1.0
    for ax, (label, image) in zip(axes[:, 0], images.items(), strict=False):
        ax.imshow(image, cmap="viridis", vmin=0.0, vmax=vmax, aspect="auto", interpolation="nearest")
        ax.set_ylabel(label, fontsize=8, rotation=0, ha="right", va="center")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_ablation(results: pd.DataFrame, metric: str) -> plt.Figure:
    """One panel per ablation factor: `metric` per setting, one dot per seed, the default setting in black."""
    part = results[results["metric"] == metric]
    factors = list(dict.fromkeys(part["factor"]))
    fig, axes = plt.subplots(1, max(len(factors), 1), figsize=(2.6 * max(len(factors), 1), 3.0), squeeze=False)
    for ax, factor in zip(axes[0], factors, strict=False):
        rows = part[part["factor"] == factor]
        settings = list(dict.fromkeys(rows["setting"].astype(str)))
        for i, setting in enumerate(settings):
            sel = rows[rows["setting"].astype(str) == setting]
            color = "k" if bool(sel["is_default"].iloc[0]) else "tab:blue"
            ax.scatter(np.full(len(sel), i), sel["value"], color=color, s=18)
            ax.plot([i - 0.2, i + 0.2], [sel["value"].mean()] * 2, color=color)
        ax.set_xticks(range(len(settings)), settings, rotation=30, fontsize=8)
        ax.set_title(factor, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(metric)
    fig.tight_layout()
    return fig


def plot_gamma_curves(choices: list[dict]) -> plt.Figure:
    """The whole validation curve of each gamma-selection file (`metrics/gamma/<model>.json`: grid, metric,
    chosen, extension), one panel a model: the metric against gamma (log axis; gamma = 0 drawn at a decade below the
    smallest non-zero value), the chosen gamma circled, the decade tried beyond an edge choice marked."""
    fig, axes = plt.subplots(1, max(1, len(choices)), figsize=(4.2 * max(1, len(choices)), 3.2), squeeze=False)
    for ax, choice in zip(axes[0], choices, strict=False):
        grid = np.asarray(choice["grid"], dtype=float)
        positive = grid[grid > 0]
        floor = positive.min() / 10 if len(positive) else 1e-6
        x = np.where(grid > 0, grid, floor)
        ax.plot(x, choice["metric"], marker="o", color="C0")
        chosen = grid.tolist().index(choice["chosen"])
        ax.plot(x[chosen], choice["metric"][chosen], "o", ms=12, mfc="none", color="C3", label="chosen")
        if choice.get("extension") is not None:
            k = grid.tolist().index(choice["extension"])
            ax.plot(x[k], choice["metric"][k], "s", ms=9, mfc="none", color="C2", label="decade beyond the edge")
        ax.set_xscale("log")
        ax.set_xlabel("gamma" + (" (0 drawn at the left end)" if (grid == 0).any() else ""))
        ax.set_ylabel(f"validation {choice['metric_name']}")
        ax.set_title(choice["model"])
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
