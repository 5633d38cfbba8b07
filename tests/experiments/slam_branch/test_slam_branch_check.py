"""The accuracy check on tiny synthetic sequences: the step errors, the SLAM branch's odometry on outputs equal to
the targets and on outputs that stand still, the JSON-ready result (strict JSON, no NaN)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from helpers.range_data import PROJECTION, make_sequence

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.errors import ParamsError
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.range_images.config import SlamBranchParams
from diffslam.experiments.slam_branch.check import (
    HEADING_TARGET_DEG,
    LENGTH_TARGET,
    check_frames,
    check_record,
    relative_truth,
    step_errors,
)
from diffslam.experiments.slam_branch.outputs import BranchRecord

ICP = branch_slam_params(SlamParams(), SlamBranchParams(association="projective", pairs="sequential")).icp
"""Sequential pairs: on this toy street's 8 sparse beams the identity start of batched pairs stops short of
the 0.5 m steps (0.43 m for the first, 1.59 m of 2.0 m after four), the constant-velocity guess does not."""


def _motion(yaw_deg: float, x: float, y: float = 0.0) -> np.ndarray:
    yaw = np.deg2rad(yaw_deg)
    T = np.eye(4)
    T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    T[:2, 3] = [x, y]
    return T


def _record(points: np.ndarray, weights: np.ndarray | None = None, icp: IcpParams = ICP, frames: int = 5
            ) -> BranchRecord:
    """A record of the box street's static scans as targets and `points` as the outputs."""
    seq = make_sequence("s", frames)
    target = seq.static[..., :3]
    ones = (np.linalg.norm(target, axis=-1) > 0).astype(np.float32)
    return BranchRecord("ae", "toy", "s", "runs/toy", points.astype(np.float32), target, ones if weights is None
                        else weights, ones, seq.poses, PROJECTION, icp)


def test_step_errors_measure_length_heading_and_translation():
    truth = torch.from_numpy(np.stack([_motion(0.0, 1.0), _motion(2.0, 2.0)]))
    assert np.allclose(step_errors(truth, truth), 0)
    est = torch.from_numpy(np.stack([_motion(0.5, 1.1), _motion(1.0, 2.0, 0.5)]))
    errors = step_errors(est, truth)
    assert errors[:, 0] == pytest.approx([0.1, np.hypot(2.0, 0.5) / 2.0 - 1.0])
    assert errors[:, 1] == pytest.approx([0.5, 1.0])
    assert errors[:, 2] == pytest.approx([0.1, 0.25])
    poses = np.stack([np.eye(4), _motion(0.0, 1.0), _motion(0.0, 1.0) @ _motion(2.0, 2.0)])
    assert torch.allclose(relative_truth(poses), truth)


def test_outputs_equal_to_the_targets_give_the_targets_errors():
    seq = make_sequence("s", 5)
    entry = check_record(_record(seq.static[..., :3]))
    assert entry["steps"]["output"] == entry["steps"]["target"]
    assert entry["median"]["output"] == entry["median"]["target"]
    assert entry["trajectories"]["output"] == entry["trajectories"]["target"]
    assert entry["median"]["target"]["length"] < LENGTH_TARGET and entry["met"]["target"]["length"] is True
    assert entry["met"]["output"] == entry["met"]["target"]
    heading = entry["median"]["target"]["heading_deg"]  # 8 beams turning 1.1 deg a scan: about 0.7 deg
    assert entry["met"]["target"]["heading"] is (heading <= HEADING_TARGET_DEG)
    truth = np.array(entry["trajectories"]["truth"])
    expected = (np.linalg.inv(seq.poses[0]) @ seq.poses)[:, :3, 3]
    assert truth.shape == (5, 3) and np.allclose(truth, expected) and np.allclose(truth[0], 0)
    assert np.allclose(entry["trajectories"]["target"][0], 0)
    assert np.allclose(entry["trajectories"]["target"], expected, atol=0.2)  # the branch follows the truth
    assert entry["true_step_m"] == pytest.approx(np.linalg.norm(np.diff(expected, axis=0), axis=1))
    assert entry["icp"] == ICP.model_dump() and entry["icp"]["association"] == "projective"
    assert entry["frames"] == 5 and all(len(v) == 4 for v in entry["steps"]["output"].values())
    json.dumps(entry, allow_nan=False)


def test_outputs_that_stand_still_miss_the_length_target():
    seq = make_sequence("s", 5)
    still = np.repeat(seq.static[:1, ..., :3], 5, axis=0)  # every output scan the first one: no motion seen
    entry = check_record(_record(still))
    assert entry["median"]["output"]["length"] == pytest.approx(1.0, abs=0.02)
    assert entry["met"]["output"]["length"] is False and entry["met"]["target"]["length"] is True
    assert np.allclose(entry["trajectories"]["output"], 0, atol=0.02)
    assert entry["median"]["output"]["length"] > LENGTH_TARGET >= entry["median"]["target"]["length"]


def test_the_record_s_icp_parameters_drive_the_odometry():
    seq = make_sequence("s", 4)
    one = check_record(_record(seq.static[..., :3], icp=ICP.model_copy(update={"iterations": 1}), frames=4))
    ten = check_record(_record(seq.static[..., :3], frames=4))
    assert one["icp"]["iterations"] == 1 and one["steps"]["target"] != ten["steps"]["target"]


def test_bad_input_is_named():
    seq = make_sequence("s", 3)
    with pytest.raises(ParamsError, match="--frames"):
        check_frames(1)
    assert check_frames(2) == 2
    with pytest.raises(ParamsError, match="at least 2 scans"):
        check_record(_record(seq.static[:1, ..., :3], frames=1))
