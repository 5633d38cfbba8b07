"""Trained baselines' outputs and targets as their SLAM branches see them: scans, weights, projection and the
branch's own ICP parameters (AE_lidar, DSLR: `branch_slam_params`; GndNet: its run folder's)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from diffslam.errors import ParamsError
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.slam_branch.outputs import ae_record, dslr_record, gndnet_record, model_record
from diffslam.train import load_model_state

pytestmark = pytest.mark.slow  # trains three tiny models (conftest.tiny_runs)


def test_ae_record_is_the_reconstruction_at_the_branch_s_stride(tiny_runs):
    params = tiny_runs.params
    record = ae_record(params.ae, params.range_images, params.slam, params.data.root, tiny_runs.runs["ae"], 4)
    assert (record.model, record.dataset, record.sequence, record.frame_step) == ("ae", "carla64", "09", 1)
    assert record.points.shape == record.target_points.shape == (4, 8, 32, 3) and record.poses.shape == (4, 4, 4)
    assert np.array_equal(record.weights, (np.linalg.norm(record.target_points, axis=-1) > 0).astype(np.float32))
    assert np.array_equal(record.weights, record.target_weights)
    assert not np.allclose(record.points, record.target_points)
    assert record.icp == branch_slam_params(params.slam, params.range_images.slam).icp
    assert record.icp.association == "projective" and record.icp.iterations == 3
    assert record.projection.height == 8 and record.projection.width == 32
    whole = ae_record(params.ae, params.range_images, params.slam, params.data.root, tiny_runs.runs["ae"], 100)
    assert whole.points.shape[0] == 8  # the whole (8-scan) sequence
    strided = params.range_images.model_copy(update={
        "slam": params.range_images.slam.model_copy(update={"pixel_stride": 2})})
    small = ae_record(params.ae, strided, params.slam, params.data.root, tiny_runs.runs["ae"], 4)
    assert small.points.shape == (4, 4, 16, 3) and small.projection.height == 4 and small.projection.width == 16
    assert np.allclose(small.target_points, record.target_points[:, ::2, ::2], atol=1e-5)
    assert set(record.npz()) == {"points", "target_points", "weights", "target_weights", "poses", "elevation_deg"}


def test_dslr_record_translates_the_dynamic_scans_of_the_run_s_data_set(tiny_runs):
    params = tiny_runs.params
    record = dslr_record(params.range_images, params.slam, params.data.root, tiny_runs.runs["dslr"], 5)
    def ae(scans: str):
        section = params.ae.model_copy(update={"scans": scans})
        return ae_record(section, params.range_images, params.slam, params.data.root, tiny_runs.runs["ae"], 5)

    dynamic, static = ae("dynamic"), ae("static")
    assert (record.dataset, record.sequence) == ("carla64", "09") and record.points.shape == (5, 8, 32, 3)
    assert not np.allclose(record.target_points, dynamic.target_points)  # the static scans are the targets
    assert np.allclose(record.target_points, static.target_points, atol=1e-3)
    assert np.array_equal(record.poses, dynamic.poses) and record.icp == dynamic.icp


def test_gndnet_record_keeps_every_scan_and_the_run_s_own_icp_parameters(tiny_runs):
    params = tiny_runs.params
    other = params.slam.model_copy(update={"icp": params.slam.icp.model_copy(update={"iterations": 7})})
    # 5 scans: not whole windows of 3
    record = gndnet_record(params.gndnet, other, params.data.root, tiny_runs.runs["gndnet"], 5)
    meta = load_model_state(tiny_runs.runs["gndnet"], torch.device("cpu"))[1]
    assert record.icp.model_dump() == meta["slam"]["icp"] and record.icp.iterations == 3
    branch = params.gndnet.slam  # the run's icp is resolved with GndNet's own association
    assert (record.icp.association, record.icp.window) == (branch.association, branch.pixel_window)
    assert (record.dataset, record.sequence, record.frame_step) == ("kitti", "01", 1)
    assert record.points.shape == (5, 12, 24, 3) and record.weights.shape == (5, 12, 24)
    assert record.projection.height == 12 and record.projection.width == 24
    assert np.array_equal(record.points, record.target_points)
    assert not np.allclose(record.weights, record.target_weights)
    assert ((record.weights >= 0) & (record.weights <= 1)).all()


def test_model_record_dispatches_and_names_an_unknown_model(tiny_runs):
    p = tiny_runs.params
    sections = (p.ae, p.gndnet, p.range_images, p.slam, p.data.root)
    assert model_record(*sections, "ae", tiny_runs.runs["ae"], 3).model == "ae"
    with pytest.raises(ParamsError, match="no SLAM-branch outputs for model 'pointnet'"):
        model_record(*sections, "pointnet", tiny_runs.runs["ae"], 3)
