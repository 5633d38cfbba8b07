"""A trained baseline run's outputs and targets as scan sequences, exactly as the model's SLAM branch sees them.

For each model, the first frames of the first test sequence of its data set (or of a named sequence):
  ae      AE_lidar's reconstructions of its `ae.scans` images; targets the same images; weights (both sides):
          the target's returns; the branch's range layout at `range_images.slam.pixel_stride`.
  dslr    DSLR's translations of the dynamic images (a stage-3 run folder); targets the paired static
          images; weights and layout as AE_lidar.
  gndnet  GndNet's SLAM scans (every `frame_step`-th scan, the strided range images of `gndnet.slam`) with
          the predicted non-ground weights; targets the same points with the true weights.
Each comes with the ICP parameters its SLAM branch trains with (`branch_icp`): AE_lidar and DSLR
`slam.icp` with `range_images.slam.association` and `.pairs` (`branch_slam_params`, as their tasks), GndNet the `slam`
section stored in its run folder (which, like its `gndnet` parameters, travels with the model) with its
`gndnet.slam` association (`branch_slam_params`, as its task).
Models run on the CPU (a few frames; no training). The functions take the sections they read (`ae`, `gndnet`,
`range_images`, `slam`) and the data root (`data.root`), never the whole `Params`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.data.benchmark import open_set
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.ae.config import AEParams
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.range_images.config import PreprocessParams, RangeImageParams
from diffslam.experiments.range_images.data import build_range_sequences, load_sequences
from diffslam.experiments.range_images.losses import strided_layout
from diffslam.experiments.range_images.preprocess import RangeLayout

MODELS = ("gndnet", "dslr", "ae")
"""The baselines whose SLAM branch is checked, in the order of the paper's tables (1, 2, 4)."""


@dataclass(frozen=True)
class BranchRecord:
    """One model's output and target scans of one test sequence, as its SLAM branch registers them.

    model, dataset, sequence: e.g. "ae", "carla64", "09"; run: the run folder the outputs come from.
    points, target_points: (T, H, W, 3) float32, metres, each scan in its sensor frame, zeros where no return.
    weights, target_weights: (T, H, W) float32 in [0, 1] (AE_lidar, DSLR: both the target's returns).
    poses: (T, 4, 4) float64 true sensor-to-world poses of the T scans.
    projection: the (strided) beam model of the organised scans, for projective association.
    icp: the ICP parameters of the model's SLAM branch.
    frame_step: scans of the sequence between consecutive scans here (GndNet's `frame_step`, else 1).
    """

    model: str
    dataset: str
    sequence: str
    run: str
    points: np.ndarray
    target_points: np.ndarray
    weights: np.ndarray
    target_weights: np.ndarray
    poses: np.ndarray
    projection: SphericalProjection
    icp: IcpParams
    frame_step: int = 1

    def npz(self) -> dict[str, np.ndarray]:
        """The fields of a `benchmarks/bench_slam_branch.py --outputs` .npz file."""
        return {"points": self.points, "target_points": self.target_points, "weights": self.weights,
                "target_weights": self.target_weights, "poses": self.poses,
                "elevation_deg": np.asarray(self.projection.elevation_deg)}


def range_branch_icp(slam: SlamParams, ranges: RangeImageParams) -> IcpParams:
    """The ICP parameters of AE_lidar's and DSLR's SLAM branch (`branch_slam_params` of the `slam` section and
    `range_images.slam`, as their tasks)."""
    return branch_slam_params(slam, ranges.slam).icp


def _range_sequence(pre: PreprocessParams, root: str | Path, dataset: str, name: str, frames: int, scale_m: float):
    """The first `frames` frames of sequence `name` of `dataset` under `root`, preprocessed by `pre` with the
    model's scale."""
    bench = open_set(root, dataset)
    data = build_range_sequences(load_sequences(bench, [name], frames), bench.projection, pre.crop[dataset], pre,
                                 scale_m, frames)
    return data.sequence(name), data.layout


def _range_record(slam: SlamParams, ranges: RangeImageParams, model: str, dataset: str, name: str, run: Path,
                  pred: torch.Tensor, target: torch.Tensor, poses: np.ndarray, layout: RangeLayout) -> BranchRecord:
    """The record of (T, 2, h, w) predicted and target polar images, at the branch's pixel stride (as
    `range_slam_loss`: metric points of the strided layout, weights the target's returns)."""
    s = ranges.slam.pixel_stride
    small = strided_layout(layout, s)
    pred, target = pred[..., ::s, ::s], target[..., ::s, ::s]
    weights = (target[:, 0] > 0).float().numpy()
    return BranchRecord(model, dataset, name, str(run), small.to_xyz(pred).numpy(), small.to_xyz(target).numpy(),
                        weights, weights, np.asarray(poses[:len(pred)], dtype=np.float64), small.projection,
                        range_branch_icp(slam, ranges))


def ae_record(ae: AEParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path, run: str | Path,
              frames: int, sequence: str | None = None) -> BranchRecord:
    """AE_lidar's reconstructions of the first `frames` frames of `sequence` of its data set (None: the first
    test sequence) under `root` (`data.root`): its `ae.scans` images preprocessed by `range_images.preprocess`,
    with the branch of `range_images.slam` and `slam`."""
    from diffslam.experiments.ae.pipeline import load_autoencoder, reconstruct

    model, meta = load_autoencoder(run, torch.device("cpu"))
    dataset = meta.get("dataset", ae.dataset)
    name = sequence or open_set(root, dataset).split("test")[0]
    (dynamic, static, poses), layout = _range_sequence(ranges.preprocess, root, dataset, name, frames,
                                                       meta["scale_m"])
    images = dynamic if ae.scans == "dynamic" else static
    return _range_record(slam, ranges, "ae", dataset, name, Path(run), reconstruct(model, images), images, poses,
                         layout)


def dslr_record(ranges: RangeImageParams, slam: SlamParams, root: str | Path, run: str | Path, frames: int,
                sequence: str | None = None) -> BranchRecord:
    """DSLR's translations (dynamic -> static) of the first `frames` frames of `sequence` (None: the first test
    sequence) of the data set the stage-3 run folder `run` was trained on, under `root` (`data.root`); the
    sections as `ae_record`'s."""
    from diffslam.experiments.dslr.pipeline import dslr_splits, load_translator

    model, meta = load_translator(run, torch.device("cpu"))
    dataset = meta["dataset"]
    name = sequence or dslr_splits(open_set(root, dataset), dataset)[1][0]
    (dynamic, static, poses), layout = _range_sequence(ranges.preprocess, root, dataset, name, frames,
                                                       meta["scale_m"])
    with torch.no_grad():
        pred = torch.cat([model.translate(chunk) for chunk in dynamic.split(16)])
    return _range_record(slam, ranges, "dslr", dataset, name, Path(run), pred, static, poses, layout)


def gndnet_record(gndnet: GndNetParams, slam: SlamParams, root: str | Path, run: str | Path, frames: int,
                  sequence: str | None = None) -> BranchRecord:
    """GndNet's SLAM scans (the first `frames` of every `frame_step`-th scan) of `sequence` (None: the first
    test sequence): predicted and true non-ground weights on the same points, with the run's own gndnet and
    slam parameters (`slam`, the `slam` section, for a run that holds none). `gndnet` (the `gndnet` section)
    and `root` (`data.root`) locate the data set."""
    from diffslam.experiments.gndnet.pipeline import load_frames, load_gndnet, open_gndnet_set
    from diffslam.experiments.gndnet.task import GndNetTask

    device = torch.device("cpu")
    model, own, meta = load_gndnet(run, device)
    slam = SlamParams.model_validate(meta["slam"]) if "slam" in meta else slam
    bset = open_gndnet_set(gndnet, root)
    name = sequence or bset.split("test")[0]
    step = own.frame_step
    loaded, _ = load_frames(bset, [name], own, step, device)
    count = min(len(loaded), frames)
    if count < 2:
        raise DataError(f"{bset.path}: sequence '{name}' holds {len(loaded)} SLAM scan(s) (every {step}-th "
                        "scan): the SLAM branch needs at least 2")
    # one window of all `count` scans: the window length only groups scans, the branch's scans stay the same
    one_window = own.model_copy(update={"slam": own.slam.model_copy(update={"window": count})})
    task = GndNetTask(one_window, slam, loaded[:count], [(0, count)], bset.projection)
    task.model = model
    batch = list(range(count))
    with torch.no_grad():
        pred = task.predict(task.frames)
        scans, w_pred, w_true, projection = task.slam_scans(batch, pred)
    if projection is None:
        raise DataError(f"{bset.path}: the SLAM branch's scans are not range images (no projection)")
    poses = bset.load(name).poses[::step][:count]

    def flat(x: torch.Tensor) -> np.ndarray:
        return x.flatten(0, 1).numpy()

    return BranchRecord("gndnet", bset.name, name, str(run), flat(scans), flat(scans), flat(w_pred), flat(w_true),
                        np.asarray(poses, dtype=np.float64), projection, task.slam_params.icp, step)


def model_record(ae: AEParams, gndnet: GndNetParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path,
                 model: str, run: str | Path, frames: int, sequence: str | None = None) -> BranchRecord:
    """The record of `model` (one of `MODELS`) from its run folder `run`, on `sequence` (None: its data set's
    first test sequence; e.g. a validation sequence, to choose the branch's parameters). Each model's record
    reads its own of the sections `ae`, `gndnet`, `range_images` (`ranges`), `slam` and the data root `root`
    (`data.root`)."""
    if model == "ae":
        return ae_record(ae, ranges, slam, root, run, frames, sequence)
    if model == "dslr":
        return dslr_record(ranges, slam, root, run, frames, sequence)
    if model == "gndnet":
        return gndnet_record(gndnet, slam, root, run, frames, sequence)
    raise ParamsError(f"no SLAM-branch outputs for model '{model}' (known: {', '.join(MODELS)})")
