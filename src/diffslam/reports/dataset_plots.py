"""Figures of the prepared benchmark for the dataset report: label bird's-eye views, range images with and without
the actors, the models' input with its dynamic pixels coloured, the elevation grid against the ground returns,
the SLAM runs' trajectories.

Each function takes opened sets or loaded sequences (`diffslam.data.benchmark`) and returns a matplotlib Figure;
points and poses are metres in the sensor (or world) frame, range images (H, W, 4) with range in channel 3.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from diffslam.data.benchmark import BenchmarkSet, Sequence
from diffslam.data.frame import DYNAMIC, GROUND, STATIC

LABEL_COLOURS = {GROUND: "#a0785a", STATIC: "#3b6fb6", DYNAMIC: "#e0301e"}


def _bev(ax: plt.Axes, seq: Sequence, frame: int, title: str, extent_m: float) -> None:
    img, lab = seq.dynamic[frame], seq.labels[frame]
    valid = img[..., 3] > 0
    for value, colour in LABEL_COLOURS.items():
        sel = valid & (lab == value)
        ax.scatter(img[sel][:, 0], img[sel][:, 1], s=0.4 if value != DYNAMIC else 1.2, c=colour, linewidths=0)
    ax.set_xlim(-extent_m, extent_m)
    ax.set_ylim(-extent_m, extent_m)
    ax.set_aspect("equal")
    ax.set_title(title)


def label_views(frames: list[tuple[str, Sequence, int]], extent_m: float = 60.0) -> plt.Figure:
    """Bird's-eye views of the dynamic scans, coloured by label; `frames`: (title, sequence, frame index)."""
    fig, axes = plt.subplots(1, len(frames), figsize=(6 * len(frames), 6), squeeze=False)
    for ax, (title, seq, frame) in zip(axes[0], frames, strict=True):
        _bev(ax, seq, min(frame, len(seq) - 1), title, extent_m)
    return fig


def range_images(seq: Sequence, frame: int = 0) -> plt.Figure:
    """Range with the actors, without them, their difference (what the actors hide) and the labels."""
    dynamic, static = seq.dynamic[frame, ..., 3], seq.static[frame, ..., 3]
    fig, axes = plt.subplots(4, 1, figsize=(16, 12))
    vmax = np.percentile(dynamic[dynamic > 0], 98)
    axes[0].imshow(dynamic, aspect="auto", cmap="turbo", vmin=0, vmax=vmax)
    axes[0].set_title("range, dynamic scene (m)")
    axes[1].imshow(static, aspect="auto", cmap="turbo", vmin=0, vmax=vmax)
    axes[1].set_title("range, static scene only (m)")
    diff = np.where((dynamic > 0) & (static > 0), static - dynamic, 0)
    axes[2].imshow(diff, aspect="auto", cmap="magma", vmin=0, vmax=10)
    axes[2].set_title("static minus dynamic range (m): what the actors hide")
    label_rgb = np.ones((*seq.labels[frame].shape, 3))
    for value, colour in LABEL_COLOURS.items():
        label_rgb[seq.labels[frame] == value] = plt.matplotlib.colors.to_rgb(colour)
    axes[3].imshow(label_rgb, aspect="auto")
    axes[3].set_title("labels (white: no return)")
    fig.tight_layout()
    return fig


def dynamic_pixels(frames: list[tuple[str, Sequence, int]], crops: dict, co_moving_mps: float) -> plt.Figure:
    """The range-image models' input pixels (each set's `crops[set]`: rows, every column_step-th column) of one
    frame per set, range in grey, dynamic pixels coloured: red where the actor moves with the ego (relative
    speed under `co_moving_mps`), orange where it does not; `frames`: (set name, sequence, frame index)."""
    fig, axes = plt.subplots(len(frames), 1, figsize=(16, 2.6 * len(frames)), squeeze=False)
    for ax, (name, seq, frame) in zip(axes[:, 0], frames, strict=True):
        crop = crops[name]
        keep = (slice(crop.row_start, crop.row_stop), slice(None, None, crop.column_step))
        rng, lab = seq.dynamic[frame, ..., 3][keep], seq.labels[frame][keep]
        speed = (np.full(lab.shape, np.nan) if seq.rel_speed is None
                 else seq.rel_speed[frame][keep].astype(np.float32))
        grey = 1.0 - np.clip(rng / max(np.percentile(rng[rng > 0], 98), 1e-6), 0, 1) * 0.8
        rgb = np.repeat(np.where(rng > 0, grey, 1.0)[..., None], 3, axis=-1)
        dynamic = lab == DYNAMIC
        co = dynamic & (speed < co_moving_mps)
        rgb[dynamic & ~co] = plt.matplotlib.colors.to_rgb("#f39c12")
        rgb[co] = plt.matplotlib.colors.to_rgb("#e0301e")
        ax.imshow(rgb, aspect="auto", interpolation="nearest")
        ax.set_title(f"{name} / {seq.name} / frame {frame}: {dynamic.mean():.0%} of the input pixels dynamic, "
                     f"{co.sum() / max(dynamic.sum(), 1):.0%} of those moving with the ego")
        ax.set_yticks([])
    fig.tight_layout()
    return fig


def elevation_grid(bset: BenchmarkSet, seq: Sequence, frame: int) -> plt.Figure:
    """The true elevation (m, sensor frame) on the set's grid with the frame's ground returns, and the
    histogram of their height minus the grid's height in their cell."""
    grid, frame = bset.grid, min(frame, len(seq) - 1)
    elev, img, lab = seq.elevation[frame], seq.dynamic[frame], seq.labels[frame]
    ground = img[(lab == GROUND) & (img[..., 3] > 0)][:, :3]
    ix, iy, inside = grid.cell_index(ground)
    err = ground[inside, 2] - elev[ix[inside], iy[inside]]
    fig, axes = plt.subplots(1, 2, figsize=(15, 6))
    im = axes[0].imshow(elev.T, origin="lower", extent=(grid.x_min, grid.x_max, grid.y_min, grid.y_max),
                        cmap="terrain")
    axes[0].scatter(ground[:, 0], ground[:, 1], s=0.2, c="k", alpha=0.3)
    axes[0].set_title("elevation (m, sensor frame) and ground returns")
    fig.colorbar(im, ax=axes[0])
    axes[1].hist(err, bins=80)
    axes[1].set_title(f"ground return z - grid elevation: median |err| {np.median(np.abs(err)):.3f} m")
    return fig


def run_trajectories(runs: list[tuple[BenchmarkSet, str]], stats: dict) -> plt.Figure:
    """Ground-truth (x, y) of each (set, run), coloured by height, titled with length and turning from the
    dataset statistics (`metrics/dataset.json`)."""
    fig, axes = plt.subplots(1, len(runs), figsize=(5 * len(runs), 5), squeeze=False)
    for ax, (bset, name) in zip(axes[0], runs, strict=True):
        xyz = bset.load_poses(name)[:, :3, 3]
        figures = stats[bset.name]["sequences"][name]
        points = ax.scatter(xyz[:, 0], xyz[:, 1], c=xyz[:, 2], s=3, cmap="viridis")
        ax.plot(xyz[0, 0], xyz[0, 1], "k^")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{bset.name} run {name}: {figures['length_m']:.0f} m, {figures['turning_deg']:.0f} deg turning")
        fig.colorbar(points, ax=ax, shrink=0.7)
    return fig
