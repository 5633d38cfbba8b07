"""The GndNet task for the shared trainer: batches, L_model, the non-ground selection and the SLAM branch.

L_model (GndNet): smoothl1_weight * SmoothL1(predicted, true elevation) over cells with a known elevation
+ smoothness_weight * mean |second differences| of the prediction along x and y.
SLAM branch: every point on the grid gets a non-ground weight from an elevation map, soft
`w = sigmoid((z - h(cell) - tau) / temperature)` or hard `w = [z > h(cell) + tau]` (the paper's; its
derivative in h is zero). The predicted scans are the points with weights from the predicted elevation,
the target scans the same points with weights from the true elevation; `slam_loss` compares the odometry
of the two over windows of contiguous scans. Points off the grid (or over cells of unknown elevation)
weigh 0 in both.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn.functional as F

from diffslam.config.slam import SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.gndnet.config import GndNetParams, GndNetSelectionParams
from diffslam.experiments.gndnet.frames import GroundFrame, pillar_batch
from diffslam.models.gndnet import GndNet
from diffslam.slam import odometry, slam_loss
from diffslam.slam.reference import cached_references, fingerprint, tensor_digest

REFERENCE_CHUNK = 32
"""Windows per batched odometry call when the reference trajectories are computed."""
REFERENCES_FILE = "references.npz"
"""The reference-trajectory cache's name inside the SLAM training stage's run folder (a part of its output)."""


def nonground_weights(z: torch.Tensor, h: torch.Tensor, selection: GndNetSelectionParams) -> torch.Tensor:
    """Per-point non-ground weight in [0, 1] from point heights z and the elevation h of their cells (metres).

    Hard selection is a step function; it is kept in the autograd graph (plus 0 * s) so that its gradient
    to h is reported as the exact zero it is, rather than as a missing path.
    """
    s = z - h - selection.tau
    if selection.mode == "soft":
        return torch.sigmoid(s / selection.temperature)
    return (s > 0).to(s.dtype) + 0.0 * s


def elevation_loss(pred: torch.Tensor, target: torch.Tensor, params: GndNetParams) -> dict[str, torch.Tensor]:
    """GndNet's L_model of (B, nx, ny) predicted and true elevations (NaN = unknown, left out of SmoothL1)."""
    known = torch.isfinite(target)
    smoothl1 = F.smooth_l1_loss(pred[known], target[known], beta=params.loss.smoothl1_beta)
    smoothness = (pred[:, 2:] - 2 * pred[:, 1:-1] + pred[:, :-2]).abs().mean() + \
        (pred[:, :, 2:] - 2 * pred[:, :, 1:-1] + pred[:, :, :-2]).abs().mean()
    model = params.loss.smoothl1_weight * smoothl1 + params.loss.smoothness_weight * smoothness
    return {"model": model, "smoothl1": smoothl1, "smoothness": smoothness}


def slam_scans(frames: list[GroundFrame], pred: torch.Tensor, selection: GndNetSelectionParams
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Points (F, N, 3) and non-ground weights (pred, target: (F, N)) of F frames with predicted (F, nx, ny)
    elevation. Frames must share N (flattened range images of one sensor); zero weight off the grid."""
    points, w_true, index, on_grid = target_scans(frames, selection)
    h_pred = pred.flatten(1).gather(1, index)
    w_pred = nonground_weights(points[..., 2], h_pred, selection) * on_grid
    return points, w_pred, w_true


def target_scans(frames: list[GroundFrame], selection: GndNetSelectionParams
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """What the SLAM branch's target side needs of F frames, independent of any prediction: points (F, N, 3),
    true non-ground weights (F, N), each point's grid cell (F, N, clamped to >= 0) and whether it counts
    (on the grid over a cell of known elevation)."""
    points = torch.stack([f.points[:, :3] for f in frames])
    cells = torch.stack([f.cells for f in frames])
    truth = torch.stack([f.elevation for f in frames]).flatten(1)
    index = cells.clamp_min(0)
    h_true = truth.gather(1, index)
    on_grid = (cells >= 0) & torch.isfinite(h_true)
    w_true = nonground_weights(points[..., 2], torch.nan_to_num(h_true), selection) * on_grid
    return points, w_true.detach(), index, on_grid


class GndNetTask:
    """GndNet on a list of training frames in time order, cut into sequences for the SLAM windows.

    frames:    training frames (every `frame_step`-th scan), grouped by sequence in time order.
    sequences: (first, stop) index spans of `frames`, one per sequence, so windows never cross sequences.
    projection: the sensor's `SphericalProjection` for projective association on range images (None: clouds).
    slam: the `slam` section; the task keeps it with GndNet's own association (`branch_slam_params`).
    The model is built on the frames' device.
    """

    def __init__(self, params: GndNetParams, slam: SlamParams, frames: list[GroundFrame],
                 sequences: list[tuple[int, int]], projection: SphericalProjection | None):
        self.params, self.projection = params, projection
        self.slam_params = branch_slam_params(slam, params.slam)
        self.frames, self.sequences = frames, sequences
        self.model = GndNet(params.model).to(frames[0].points.device)
        self._reference: dict[int, torch.Tensor] = {}

    def windows(self) -> list[list[int]]:
        """Non-overlapping windows of `slam.window` contiguous frames inside each sequence."""
        t = self.params.slam.window
        return [list(range(s, s + t)) for first, stop in self.sequences for s in range(first, stop - t + 1, t)]

    def batches(self, slam: bool, generator: torch.Generator) -> list[list[int]]:
        """Shuffled batches of frame indices: `batch_size` frames, or on SLAM epochs `windows_per_batch`
        windows of contiguous frames (concatenated, in time order within each window)."""
        if slam:
            windows = self.windows()
            order = torch.randperm(len(windows), generator=generator).tolist()
            per = self.params.slam.windows_per_batch
            return [sum((windows[i] for i in order[k:k + per]), []) for k in range(0, len(order), per)]
        order = torch.randperm(len(self.frames), generator=generator).tolist()
        size = self.params.training.batch_size
        return [order[k:k + size] for k in range(0, len(order), size)]

    def predict(self, frames: list[GroundFrame]) -> torch.Tensor:
        """(B, nx, ny) predicted elevation of a list of frames."""
        return self.model(pillar_batch(frames, self.params.grid))

    def losses(self, batch: list[int], slam: bool) -> dict[str, torch.Tensor]:
        """L_model terms of the batch and, on SLAM epochs, L_slam over its windows."""
        frames = [self.frames[i] for i in batch]
        pred = self.predict(frames)
        terms = elevation_loss(pred, torch.stack([f.elevation for f in frames]), self.params)
        if slam:
            terms["slam"] = self.slam_term(batch, pred)
        return terms

    def slam_scans(self, batch: list[int], pred: torch.Tensor
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, SphericalProjection | None]:
        """Windows of the batch for `slam_loss`: scans (B, T, h, w, 3) (strided range images; (B, T, N, 3)
        clouds without a projection), predicted and true non-ground weights, and the strided projection."""
        frames = [self.frames[i] for i in batch]
        points, w_pred, w_true = slam_scans(frames, pred, self.params.selection)
        scans, (w_pred, w_true), projection = self._windows(frames, points, w_pred, w_true)
        return scans, w_pred, w_true, projection

    def target_windows(self, batch: list[int]
                       ) -> tuple[torch.Tensor, torch.Tensor, SphericalProjection | None]:
        """The target side of `slam_scans` (scans, true weights, projection) without a prediction."""
        frames = [self.frames[i] for i in batch]
        points, w_true, _, _ = target_scans(frames, self.params.selection)
        scans, (w,), projection = self._windows(frames, points, w_true)
        return scans, w, projection

    def _windows(self, frames: list[GroundFrame], points: torch.Tensor, *weights: torch.Tensor):
        """(F, N, 3) points and (F, N) weights of consecutive windows of `slam.window` frames -> (B, T, ...)
        strided range images (clouds without a projection), with the strided projection."""
        t, shape = self.params.slam.window, frames[0].image_shape
        if self.projection is None or shape is None:
            return (points.reshape(-1, t, points.shape[1], 3),
                    tuple(w.reshape(-1, t, points.shape[1]) for w in weights), None)
        rs, cs = self.params.slam.row_stride, self.params.slam.col_stride
        width = shape[1] // cs

        def strided(x: torch.Tensor) -> torch.Tensor:
            return x.reshape(-1, t, *shape, *x.shape[2:])[:, :, ::rs, cs // 2::cs][:, :, :, :width]

        projection = SphericalProjection(self.projection.elevation_deg[::rs], width)
        return strided(points), tuple(strided(w) for w in weights), projection

    def references_fingerprint(self) -> str:
        """What the reference trajectories depend on: the ICP parameters, the selection, the window and
        strides, the projection, the sequences' spans and the target side of every frame (points, cells and
        true elevation)."""
        data = tensor_digest(*(t for f in self.frames for t in (f.points[:, :3], f.cells, f.elevation)))
        return fingerprint(self.slam_params, self.params.selection.model_dump_json(),
                           self.params.slam.model_dump_json(), repr(self.projection), repr(self.sequences), data)

    def prepare_references(self, path: str | Path | None = None) -> None:
        """Compute (or read from the cache file `path`, None: not cached) the reference trajectories (odometry
        on the true non-ground points) of every training window, keyed by the window's first frame, in
        batched odometry calls of `REFERENCE_CHUNK` windows. They do not depend on the model, so the training
        entry point calls this before the first SLAM epoch and no epoch pays for it."""
        self._reference = cached_references(path, self.references_fingerprint(), [w[0] for w in self.windows()],
                                            self._reference_poses, REFERENCE_CHUNK)

    def _reference_poses(self, firsts: list[int]) -> torch.Tensor:
        """(len(firsts), T, 4, 4) odometry on the true non-ground points of the windows starting at `firsts`."""
        t = self.params.slam.window
        scans, w_true, projection = self.target_windows([s + i for s in firsts for i in range(t)])
        with torch.no_grad():
            return odometry(scans, w_true, config=self.slam_params.icp, projection=projection)

    def slam_term(self, batch: list[int], pred: torch.Tensor) -> torch.Tensor:
        """L_slam of the batch's consecutive windows of `slam.window` frames with their predicted elevation,
        against the reference trajectories of `prepare_references` (those of windows it has not computed are
        computed, uncached, on first use)."""
        scans, w_pred, w_true, projection = self.slam_scans(batch, pred)
        firsts = batch[::self.params.slam.window]
        missing = [k for k in firsts if k not in self._reference]
        if missing:
            self._reference.update(zip(missing, self._reference_poses(missing), strict=True))
        reference = torch.stack([self._reference[k] for k in firsts]).to(scans.device)
        return slam_loss(scans, scans, w_pred, w_true, config=self.slam_params, projection=projection,
                         reference=reference)
