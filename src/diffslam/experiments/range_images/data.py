"""Paired range-image data for AE_lidar and DSLR: benchmark sequences -> preprocessed tensors, SLAM windows.

A `RangeSequences` holds the preprocessed (N, 2, h, w) dynamic and static polar images of several sequences
back to back, with each sequence's frame span and ground-truth poses, so that training can draw batches of
single frames (the models' losses) and windows of contiguous frames (the SLAM loss) from the same tensors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from diffslam.data.benchmark import Sequence
from diffslam.errors import DataError
from diffslam.experiments.range_images.config import CropParams, PreprocessParams
from diffslam.experiments.range_images.preprocess import RangeLayout, planar_maximum, to_polar


@dataclass
class RangeSequences:
    """Preprocessed paired scans of several sequences.

    dynamic, static: (N, 2, h, w) float32 normalised polar images (d, z) / layout.scale_m.
    spans: per sequence (name, first, stop) indices into the N frames (contiguous frames of one sequence).
    poses: per sequence (T_i, 4, 4) float64 ground-truth sensor poses of its frames.
    """

    dynamic: torch.Tensor
    static: torch.Tensor
    spans: list[tuple[str, int, int]]
    poses: list[np.ndarray]
    layout: RangeLayout

    def __len__(self) -> int:
        return self.dynamic.shape[0]

    def windows(self, starts: list[int], window: int, images: torch.Tensor) -> torch.Tensor:
        """(B, T, 2, h, w): the windows of `images` (a (N, 2, h, w) tensor) starting at `starts`."""
        index = torch.tensor(starts)[:, None] + torch.arange(window)[None, :]
        return images[index]

    def sequence(self, name: str) -> tuple[torch.Tensor, torch.Tensor, np.ndarray]:
        """(dynamic, static, poses) of one sequence."""
        for (seq, first, stop), poses in zip(self.spans, self.poses, strict=True):
            if seq == name:
                return self.dynamic[first:stop], self.static[first:stop], poses
        raise DataError(f"sequence '{name}' is not among the loaded {[s for s, _, _ in self.spans]}")


def frames_per_sequence(total: int, sequences: int) -> int:
    """Frames to take from each of `sequences` sequences so that about `total` frames are used (at least 1)."""
    return max(1, -(-total // max(sequences, 1)))


def load_sequences(benchmark, names: list[str], max_frames: int | None = None) -> list[tuple[str, Sequence]]:
    """[(name, Sequence)] of the named sequences of a `BenchmarkSet`, each cut to its first `max_frames` frames
    before xyz is rebuilt (so only the frames used cost memory and time)."""
    out = []
    for name in names:
        seq = benchmark.load(name, max_frames)
        if len(seq) == 0:
            raise DataError(f"{benchmark.path}: sequence '{name}' holds no frames")
        out.append((name, seq))
    return out


def normalising_scale(sequences: list[tuple[str, Sequence]], params: PreprocessParams, max_frames_each: int) -> float:
    """The global maximum (metres) of a training set: over its static and dynamic scans."""
    return max(
        max(planar_maximum(seq.static[:max_frames_each], params), planar_maximum(seq.dynamic[:max_frames_each], params))
        for _, seq in sequences
    )


def build_range_sequences(sequences: list[tuple[str, Sequence]], sensor, crop: CropParams, params: PreprocessParams,
                          scale_m: float, max_frames_each: int) -> RangeSequences:
    """Preprocess the first `max_frames_each` frames of each (name, Sequence) with the layout of `sensor`."""
    dyn, sta, spans, poses = [], [], [], []
    first = 0
    for name, seq in sequences:
        dyn.append(to_polar(np.asarray(seq.dynamic[:max_frames_each]), crop, params, scale_m, f"{name} dynamic"))
        sta.append(to_polar(np.asarray(seq.static[:max_frames_each]), crop, params, scale_m, f"{name} static"))
        count = dyn[-1].shape[0]
        spans.append((name, first, first + count))
        poses.append(np.asarray(seq.poses[:max_frames_each], dtype=np.float64))
        first += count
    if not spans:
        raise DataError("no sequences to load")
    return RangeSequences(torch.from_numpy(np.concatenate(dyn)), torch.from_numpy(np.concatenate(sta)), spans, poses,
                          RangeLayout.from_sensor(sensor, crop, scale_m))
