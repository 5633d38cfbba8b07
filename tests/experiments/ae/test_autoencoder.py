"""AE_lidar: Caccia's preprocessing, the model, the SLAM branch, training on the schedule and Tables 4 / A2."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch
from helpers.range_data import PROJECTION, make_sequence, make_set, small_params

from diffslam.config.slam import SlamParams
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.ae.tables import TABLE4
from diffslam.experiments.catalogue import Params
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.common.paths import curves_file, run_dir
from diffslam.experiments.range_images.config import CropParams, ModelParams, PreprocessParams, SlamBranchParams
from diffslam.experiments.range_images.losses import (
    chamfer_per_scan,
    range_slam_loss,
    reference_trajectories,
)
from diffslam.experiments.range_images.preprocess import RangeLayout, fill_row_holes, planar_maximum, to_polar
from diffslam.models.autoencoder import RangeAutoencoder
from diffslam.train import load_model_state

CROP = CropParams(row_start=0, row_stop=8, column_step=2)
PRE = PreprocessParams(min_planar_radius_m=1.0)


def test_fill_row_holes_takes_the_nearest_valid_column():
    polar = np.zeros((1, 2, 1, 6), np.float32)
    polar[0, :, 0] = [[1, 0, 0, 0, 5, 0], [10, 0, 0, 0, 50, 0]]
    valid = polar[:, 0] > 0
    filled = fill_row_holes(polar, valid)
    assert filled[0, 0, 0].tolist() == [1, 1, 1, 5, 5, 5]
    assert filled[0, 1, 0].tolist() == [10, 10, 10, 50, 50, 50]
    empty = fill_row_holes(np.zeros((1, 2, 1, 4), np.float32), np.zeros((1, 1, 4), bool))
    assert not empty.any()


def test_polar_round_trip_and_projective_association_are_exact():
    seq = make_sequence("a", 2)
    scale = planar_maximum(seq.static, PRE)
    polar = to_polar(seq.static, CROP, PRE, scale)
    assert polar.shape == (2, 2, 8, 32) and np.abs(polar).max() <= 1.0
    layout = RangeLayout.from_sensor(PROJECTION, CROP, scale)
    xyz = layout.to_xyz(torch.from_numpy(polar).double())
    original = seq.static[:, :, ::2, :3]
    valid = np.hypot(original[..., 0], original[..., 1]) >= PRE.min_planar_radius_m
    assert np.allclose(xyz.numpy()[valid], original[valid], atol=1e-4)
    row, col, _ = layout.projection.project(xyz)
    assert (col == torch.arange(32)).all() and (row == torch.arange(8)[:, None]).all()


def test_preprocessing_rejects_bad_scans():
    seq = make_sequence("a", 1)
    bad = seq.static.copy()
    bad[0, 0, 0, 0] = np.nan
    with pytest.raises(DataError, match="NaN"):
        to_polar(bad, CROP, PRE, 10.0, "run 7")
    with pytest.raises(DataError, match="exceed"):
        to_polar(seq.static, CropParams(row_start=0, row_stop=40), PRE, 10.0)
    with pytest.raises(DataError, match="no returns"):
        planar_maximum(np.zeros((1, 4, 4, 5), np.float32), PRE)


def test_autoencoder_shapes_and_size_check():
    model = RangeAutoencoder(40, 256, ModelParams())
    out = model(torch.randn(2, 2, 40, 256))
    assert out.shape == (2, 2, 40, 256) and out.abs().max() <= 1
    assert model.encode(torch.randn(2, 2, 40, 256)).shape == (2, ModelParams().latent)
    with pytest.raises(ParamsError, match="does not divide"):
        RangeAutoencoder(36, 256, ModelParams())


def test_group_norm_reconstructs_each_scan_alone_and_batch_norm_is_caccias():
    """`norm: group`: a scan's reconstruction in training mode does not depend on the other scans of its batch;
    `norm: batch` (the default, Caccia's) couples them through the batch statistics."""
    torch.manual_seed(0)
    scans = torch.randn(4, 2, 16, 64)
    for norm, alone in (("group", True), ("batch", False)):
        model = RangeAutoencoder(16, 64, ModelParams(base_channels=8, stages=2, latent=8, norm=norm)).train()
        kinds = {type(m) for m in model.modules()}
        assert (torch.nn.GroupNorm in kinds, torch.nn.BatchNorm2d in kinds) == (alone, not alone)
        same = torch.allclose(model(scans)[:2], model(scans[:2]), atol=1e-6)
        assert same == alone


def test_dense_bottleneck_is_the_map_covering_convolution():
    """The encoder's last layer and the decoder's first are Caccia's map-covering (transposed) convs, as matrices."""
    torch.manual_seed(0)
    model = RangeAutoencoder(16, 64, ModelParams(base_channels=4, stages=2, latent=8))
    features = torch.randn(3, 8, 4, 16)
    conv = torch.nn.Conv2d(8, 8, (4, 16))
    conv.weight.data = model.encoder.to_code.weight.data.view(8, 8, 4, 16)
    conv.bias.data = model.encoder.to_code.bias.data
    torch.testing.assert_close(model.encoder.to_code(features.flatten(1)), conv(features).flatten(1))
    codes = torch.randn(3, 8)
    deconv = torch.nn.ConvTranspose2d(8, 8, (4, 16), bias=False)
    deconv.weight.data = model.decoder.from_code.weight.data.view(8, 4, 16, 8).permute(3, 0, 1, 2)
    torch.testing.assert_close(model.decoder.from_code(codes).view(3, 8, 4, 16), deconv(codes[:, :, None, None]))


def test_slam_branch_is_zero_at_the_target_and_differentiable():
    seq = make_sequence("a", 3)
    scale = planar_maximum(seq.static, PRE)
    target = torch.from_numpy(to_polar(seq.static, CROP, PRE, scale))[None]
    layout = RangeLayout.from_sensor(PROJECTION, CROP, scale)
    slam = branch_slam_params(SlamParams(), SlamBranchParams(window=3))
    assert float(range_slam_loss(target.clone(), target, layout, slam, 1)) == pytest.approx(0, abs=1e-8)
    pred = (target + 0.003 * torch.randn_like(target, generator=torch.Generator().manual_seed(0))).requires_grad_()
    loss = range_slam_loss(pred, target, layout, slam, 1)
    loss.backward()
    assert torch.isfinite(loss) and loss > 0 and pred.grad.abs().sum() > 0
    cached = reference_trajectories(target, layout, slam, 1)
    assert float(range_slam_loss(pred, target, layout, slam, 1, cached)) == pytest.approx(float(loss))


def test_branch_association_and_pairs_replace_the_slam_sections_once():
    slam = SlamParams()
    resolved = branch_slam_params(slam, SlamBranchParams(association="projective", pairs="batched"))
    assert slam.icp.association == "nearest" and resolved.icp.association == "projective"
    assert slam.icp.pairs == "sequential" and resolved.icp.pairs == "batched"
    original = resolved.icp.model_copy(update={"association": "nearest", "pairs": "sequential"})
    assert original == slam.icp and resolved.loss == slam.loss
    assert branch_slam_params(slam, SlamBranchParams(pairs="sequential")).icp.pairs == "sequential"


def test_chamfer_per_scan_is_zero_for_identical_scans_and_grows_with_error():
    seq = make_sequence("a", 2)
    scale = planar_maximum(seq.static, PRE)
    target = torch.from_numpy(to_polar(seq.static, CROP, PRE, scale))
    layout = RangeLayout.from_sensor(PROJECTION, CROP, scale)
    assert np.allclose(chamfer_per_scan(target, target, layout), 0)
    small, large = (chamfer_per_scan(target * f, target, layout) for f in (1.01, 1.05))
    assert (small > 0).all() and (large > small).all()


def ae_sections(params: Params) -> tuple:
    """What the `ae` commands unpack from `params` for training and gamma selection."""
    return params.ae, params.range_images, params.slam, params.runtime, params.data.root


@pytest.fixture(scope="module")
def ae_runs(tmp_path_factory):
    from diffslam.experiments.ae.pipeline import paper_params, train_autoencoder

    root = tmp_path_factory.mktemp("ae")
    make_set(root / "data", "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09", "10"], "slam": ["0"]})
    params = Params.model_validate(small_params(root / "data"))
    for variant in ("baseline", "slam"):
        train_autoencoder(*ae_sections(params), variant, 0, run_dir(root / "models/ae/carla64", variant, 0),
                          curves_file(root / "metrics/curves/ae/carla64", variant, 0))
    # the paper's autoencoder's row (ae_paper): the baseline with Caccia's vector code, in the `paper` folder
    train_autoencoder(paper_params(params.ae), *ae_sections(params)[1:], "baseline", 0,
                      run_dir(root / "models/ae/carla64", "paper", 0), curves_file(root / "metrics/curves/ae/carla64",
                                                                                  "paper", 0))
    return root, params


@pytest.mark.slow
def test_training_follows_the_schedule(ae_runs):
    root, _ = ae_runs
    slam = pd.read_csv(root / "metrics/curves/ae/carla64/slam/seed0.csv")
    base = pd.read_csv(root / "metrics/curves/ae/carla64/baseline/seed0.csv")
    assert slam["slam"].tolist() == [0, 1, 0] and base["slam"].tolist() == [0, 0, 0]  # last epoch: model only
    assert base["windows"].tolist() == slam["windows"].tolist() == [0, 1, 0]  # the matched control
    assert slam["loss_slam"].iloc[1:2].notna().all() and base["loss_slam"].isna().all()
    assert (root / "models/ae/carla64/slam/seed0/model.pt").is_file()
    assert (root / "models/ae/carla64/slam/seed0/references.npz").is_file()  # the SLAM run's reference cache
    assert not (root / "models/ae/carla64/baseline/seed0/references.npz").exists()


@pytest.mark.slow
def test_evaluation_writes_tables_with_the_papers_keys(ae_runs):
    from diffslam.experiments.ae.pipeline import (
        chamfer_summary,
        evaluate_autoencoder,
        load_autoencoder,
        write_autoencoder_tables,
    )

    root, params = ae_runs
    records = evaluate_autoencoder(params.ae, params.range_images.preprocess, params.runtime, params.data.root,
                                   root / "models/ae/carla64")
    tables = write_autoencoder_tables(records, root / "tables", root / "records")
    t4 = pd.read_csv(root / "tables/table4_ae_chamfer.csv", dtype={"run": str})
    ours = t4["variant"].isin(["baseline", "slam"])
    assert set(t4["run"]) == {"avg_9_14"} and t4.loc[ours, "paper"].notna().all()
    assert t4.loc[~ours, "paper"].isna().all()  # the paper reports no row of its architecture beside its own
    a2 = tables["tableA2"]
    assert set(a2["run"]) == {"08", "09", "10"} and (a2["mean"] > 0).all()
    assert a2.loc[(a2["run"] == "08") & a2["variant"].isin(["baseline", "slam"]), "paper"].notna().all()
    assert set(a2["variant"]) == {"baseline", "slam", "ae_paper"}
    assert load_autoencoder(root / "models/ae/carla64/paper/seed0", "cpu")[0].encode(
        torch.zeros(1, 2, 8, 32)).shape == (1, params.range_images.model.latent)
    by_seed = records[records["table"] == "tableA2"].groupby("variant")["value"]
    summary = chamfer_summary(records)
    for variant in ("baseline", "slam"):
        runs = summary[variant]["seed0"]
        assert runs["avg_9_14"] == pytest.approx(np.mean([runs["per_run"]["09"], runs["per_run"]["10"]]))
        assert runs["avg_8_14"] == pytest.approx(by_seed.get_group(variant).mean())
    assert TABLE4.paper[("carla64", "avg_9_14", "chamfer", "slam")] == 2.83
    assert (root / "records/table4_ae_chamfer.csv").is_file()


@pytest.mark.slow
def test_gamma_selection_scores_the_validation_block_and_the_slam_run_reads_it(ae_runs, tmp_path):
    from diffslam.experiments.ae.pipeline import ae_steps, train_autoencoder
    from diffslam.experiments.common.flow import select_gamma

    root, params = ae_runs
    training = params.ae.training.model_copy(update={"gamma": "auto", "gamma_grid": [0.01, 1.0]})
    params = params.model_copy(update={"ae": params.ae.model_copy(update={"training": training})})
    steps = ae_steps(params.ae, params.range_images, params.slam, params.data.root)
    choice = select_gamma(steps, params.runtime, tmp_path / "gamma" / "ae.json")
    written = json.loads((tmp_path / "gamma" / "ae.json").read_text())
    assert written["metric_name"] == "chamfer" and written["chosen"] == choice.chosen
    # a two-value grid's winner is at an edge: the decade beyond it is tried too
    assert written["grid"] == sorted([0.01, 1.0, written["extension"]]) and written["extension"] in (0.001, 10.0)
    assert all(np.isfinite(written["metric"]))
    assert written["chosen"] == written["grid"][int(np.argmin(written["metric"]))]
    run = tmp_path / "slam"
    train_autoencoder(*ae_sections(params), "slam", 0, run, tmp_path / "slam.csv",
                      gamma_path=tmp_path / "gamma" / "ae.json")
    assert load_model_state(run)[1]["gamma"] == choice.chosen
    with pytest.raises(DataError, match="no gamma-selection file"):
        train_autoencoder(*ae_sections(params), "slam", 0, tmp_path / "x", tmp_path / "x.csv",
                          gamma_path=tmp_path / "none.json")
