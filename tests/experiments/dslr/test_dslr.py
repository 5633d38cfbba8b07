"""DSLR: the pair discriminator, the three stages (frozen parts stay frozen), Tables 2, A1 and 3 end to end."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch
import yaml
from helpers.range_data import make_set, small_params

from diffslam.errors import DataError
from diffslam.experiments.catalogue import Params
from diffslam.experiments.common.paths import curves_file, run_dir
from diffslam.experiments.dslr.config import DiscriminatorParams
from diffslam.experiments.dslr.pipeline import dslr_splits
from diffslam.experiments.range_images.config import ModelParams
from diffslam.models.autoencoder import RangeAutoencoder
from diffslam.models.dslr import DSLR, PairDiscriminator


def test_dslr_modules_shapes_and_encoder_copy():
    ae = RangeAutoencoder(8, 32, ModelParams(base_channels=4, latent=8))
    model = DSLR(ae, PairDiscriminator(8, DiscriminatorParams()))
    x = torch.randn(3, 2, 8, 32)
    assert model.translate(x).shape == x.shape
    assert model.discriminator(ae.encode(x), ae.encode(x)).shape == (3,)
    with torch.no_grad():
        for p in ae.encoder.parameters():
            p.add_(1.0)
    model.start_adversarial()
    model.eval()
    assert torch.allclose(model.dynamic_encoder(x), ae.encode(x))


class _FakeSet:
    def __init__(self, splits):
        self.splits = splits

    def split(self, name):
        return self.splits[name]


def test_kitti_split_trains_on_every_sequence_but_08():
    bench = _FakeSet({"train": ["00", "02", "08", "10"], "test": ["01", "05"]})
    assert dslr_splits(bench, "kitti") == (["00", "01", "02", "05", "10"], ["08"])
    assert dslr_splits(bench, "carla64") == (["00", "02", "08", "10"], ["01", "05"])
    with pytest.raises(DataError, match="08"):
        dslr_splits(_FakeSet({"train": ["00"], "test": ["01"]}), "kitti")


@pytest.fixture(scope="module")
def dslr_runs(tmp_path_factory):
    from diffslam.experiments.dslr.pipeline import pretrain, train_adversarial

    root = tmp_path_factory.mktemp("dslr")
    make_set(root / "data", "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09", "10"], "slam": ["0"]},
             frames=8)
    raw = small_params(root / "data")
    raw["dslr"]["model"] = {"arch": "paper"}  # the paper's translator here; the inpainting one in its own test
    params = Params.model_validate(raw)
    runs, curves = root / "models/dslr/carla64", root / "metrics/curves/dslr/carla64"
    sections = (params.dslr, params.range_images, params.slam, params.runtime, params.data.root)
    pretrain(*sections, "carla64", 0, runs / "pretrain/seed0", curves / "pretrain/seed0.csv")
    for variant in ("baseline", "slam"):
        train_adversarial(*sections, "carla64", variant, 0, runs / "pretrain/seed0", run_dir(runs, variant, 0),
                          curves_file(curves, variant, 0))
    # the paper's translator's row (dslr_paper): the baseline trained into the `paper` folder
    train_adversarial(*sections, "carla64", "baseline", 0, runs / "pretrain/seed0", run_dir(runs, "paper", 0),
                      curves_file(curves, "paper", 0))
    return root, params


@pytest.mark.slow
def test_adversarial_stage_trains_only_the_dynamic_encoder(dslr_runs):
    from diffslam.experiments.dslr.pipeline import load_translator
    from diffslam.train import load_model_state

    root, _ = dslr_runs
    ae_state, _ = load_model_state(root / "models/dslr/carla64/pretrain/seed0/autoencoder")
    model, meta = load_translator(root / "models/dslr/carla64/slam/seed0", torch.device("cpu"))
    for key, value in model.autoencoder.state_dict().items():
        assert torch.equal(value, ae_state[key]), key
    moved = [not torch.equal(v, ae_state[f"encoder.{k}"]) for k, v in model.dynamic_encoder.state_dict().items()
             if v.is_floating_point()]
    assert any(moved)
    curves = pd.read_csv(root / "metrics/curves/dslr/carla64/slam/seed0.csv")
    assert curves["slam"].tolist() == [0, 1, 0] and curves["loss_slam"].iloc[1:2].notna().all()  # last: model only
    assert "loss_adversarial" in curves and meta["variant"] == "slam"
    disc = pd.read_csv(root / "metrics/curves/dslr/carla64/pretrain/seed0_discriminator.csv")
    assert "loss_accuracy" in disc


@pytest.mark.slow
def test_chamfer_and_navigation_tables(dslr_runs):
    from diffslam.experiments.dslr.evaluation import evaluate_dslr_chamfer, write_dslr_chamfer_tables
    from diffslam.experiments.dslr.navigation import navigate_dslr, write_navigation_table

    root, params = dslr_runs
    pre, root_data = params.range_images.preprocess, params.data.root
    tables = write_dslr_chamfer_tables(evaluate_dslr_chamfer(params.dslr, pre, params.runtime, root_data,
                                                             root / "models/dslr"), root / "tables", root / "records")
    t2, a1 = tables["table2"], tables["tableA1"]
    assert set(t2["variant"]) == {"baseline", "slam", "dslr_paper"}
    assert set(t2["metric"]) == set(a1["metric"]) == {"chamfer", "chamfer_dynamic", "chamfer_static"}
    compared = (t2["metric"] == "chamfer") & t2["variant"].isin(["baseline", "slam"])
    assert set(t2["run"]) == {"avg_9_14"} and t2.loc[compared, "paper"].notna().all()
    assert set(a1["run"]) == {"09", "10"} and (a1.loc[a1["metric"] == "chamfer", "mean"] > 0).all()
    for variant in ("baseline", "slam", "dslr_paper"):
        for metric in ("chamfer", "chamfer_dynamic", "chamfer_static"):
            runs = a1.loc[(a1["variant"] == variant) & (a1["metric"] == metric), "mean"]
            cell = (t2["variant"] == variant) & (t2["metric"] == metric)
            assert t2.loc[cell, "mean"].item() == pytest.approx(runs.mean())
    records, reports = navigate_dslr(params.navigation, params.dslr, pre, params.runtime, root_data,
                                     root / "models/dslr", root / "traj")
    t3 = write_navigation_table(records, root / "tables", root / "records")
    assert set(t3["variant"]) == {"baseline", "slam", "dynamic_input", "true_static", "oracle_fill",
                                  "oracle_delete", "dufomap", "visibility"}
    assert set(t3["metric"]) == {"ate", "rpe_trans", "rpe_rot", "kiss_ate", "kiss_rpe_trans", "kiss_rpe_rot"}
    assert np.isfinite(t3["mean"]).all()
    primary = t3["metric"].isin(["ate", "rpe_trans", "rpe_rot"])
    assert t3.loc[(t3["variant"] == "slam") & primary, "paper"].notna().all()  # beside the primary odometry's
    assert t3.loc[~primary, "paper"].isna().all()
    folder = root / "traj/carla64/0"
    for name in ("ground_truth", "dynamic_input", "true_static", "baseline_seed0", "slam_seed0"):
        assert np.loadtxt(folder / f"{name}.txt").shape == (8, 12)
        if name != "ground_truth":  # one ground truth a run, beside the primary odometry's trajectories
            assert np.loadtxt(folder / "kiss_icp" / f"{name}.txt").shape == (8, 12)
    assert reports["frame_icp"]["carla64"]["0"]["slam_seed0"]["poses"] == 8
    assert reports["kiss_icp"]["carla64"]["0"]["slam_seed0"]["poses"] == 8


@pytest.mark.slow
def test_inpainting_stage_3_trains_only_the_translator_and_keeps_static_pixels(dslr_runs, tmp_path):
    from diffslam.experiments.dslr.evaluation import evaluate_dslr_chamfer, translate
    from diffslam.experiments.dslr.pipeline import load_dslr_training, load_translator, train_adversarial
    from diffslam.models.dslr import InpaintingDSLR
    from diffslam.train import load_model_state

    root, params = dslr_runs
    params = params.model_copy(update={"dslr": params.dslr.model_copy(
        update={"model": params.dslr.model.model_copy(update={"arch": "inpaint", "validity_head": True})})})
    pretrained = root / "models/dslr/carla64/pretrain/seed0"
    run = tmp_path / "models/dslr/carla64/baseline/seed0"
    train_adversarial(params.dslr, params.range_images, params.slam, params.runtime, params.data.root, "carla64",
                      "slam", 0, pretrained, run, tmp_path / "c.csv")  # L_slam through the mask
    model, meta = load_translator(run, torch.device("cpu"))
    assert isinstance(model, InpaintingDSLR) and meta["translator"]["arch"] == "inpaint"
    ae_state, _ = load_model_state(pretrained / "autoencoder")
    for key, value in model.autoencoder.state_dict().items():
        assert torch.equal(value, ae_state[key]), key
    curves = pd.read_csv(tmp_path / "c.csv")
    assert {"loss_mask", "loss_inpaint", "loss_adversarial", "loss_validity"} <= set(curves.columns)
    assert curves["loss_slam"].notna().any() and np.isfinite(curves["loss_model"]).all()
    dynamic = load_dslr_training(params.dslr, params.range_images.preprocess, params.data.root,
                                 "carla64").dynamic[:4]
    out = translate(model, dynamic)
    with torch.no_grad():
        _, logits, validity = model.translator(dynamic)
    kept = ((logits <= 0) & (validity > 0)).expand_as(dynamic)
    assert torch.equal(out[kept], dynamic[kept])
    assert (out[(validity <= 0).expand_as(out)] == 0).all()
    for folder in ("slam", "paper"):  # evaluation reads both variants and the paper's translator
        (tmp_path / "models/dslr/carla64" / folder).symlink_to(run.parent)
    records = evaluate_dslr_chamfer(params.dslr.model_copy(update={"seeds": [0]}), params.range_images.preprocess,
                                    params.runtime, params.data.root, tmp_path / "models/dslr")
    assert np.isfinite(records["value"]).all() and (records["value"] > 0).all()


def test_cli_rejects_an_unknown_variant_and_dataset(tmp_path):
    from typer.testing import CliRunner

    from diffslam.cli import app
    from diffslam.errors import ParamsError

    runner = CliRunner()
    paths = ["--out", str(tmp_path / "run"), "--curves", str(tmp_path / "curves.csv")]
    result = runner.invoke(app, ["train", "dslr", "--dataset", "carla64", "--variant", "slamm", "--seed", "0",
                                 "--pretrained", str(tmp_path / "pretrain"), "--gamma", str(tmp_path / "g.json"),
                                 *paths])
    assert isinstance(result.exception, ParamsError) and "slamm" in str(result.exception)
    result = runner.invoke(app, ["train", "dslr-pretrain", "--dataset", "carla65", "--seed", "0", *paths])
    assert isinstance(result.exception, ParamsError) and "carla65" in str(result.exception)


@pytest.mark.slow
def test_gamma_command_scores_carla64_validation_and_stage_3_reads_it(dslr_runs, tmp_path):
    import json

    from typer.testing import CliRunner

    from diffslam.cli import app
    from diffslam.train import load_model_state

    root, params = dslr_runs
    training = params.dslr.training.model_copy(update={"gamma": "auto", "gamma_grid": [0.01, 1.0]})
    params = params.model_copy(update={"dslr": params.dslr.model_copy(update={"training": training})})
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(params.model_dump()))
    pretrained = root / "models/dslr/carla64/pretrain/seed0"
    out = tmp_path / "gamma" / "dslr.json"
    result = CliRunner().invoke(app, ["train", "dslr-gamma", "--pretrained", str(pretrained), "--out", str(out),
                                      "--params", str(params_file)])
    assert result.exit_code == 0, result.output
    choice = json.loads(out.read_text())
    assert choice["metric_name"] == "chamfer" and len(choice["metric"]) == 3  # with the decade beyond the edge
    assert choice["grid"] == sorted([0.01, 1.0, choice["extension"]]) and choice["extension"] in (0.001, 10.0)
    assert choice["chosen"] == choice["grid"][int(np.argmin(choice["metric"]))]
    from diffslam.experiments.dslr.pipeline import train_adversarial

    run = tmp_path / "slam"
    train_adversarial(params.dslr, params.range_images, params.slam, params.runtime, params.data.root, "carla64",
                      "slam", 0, pretrained, run, tmp_path / "c.csv", gamma_path=out)
    assert load_model_state(run)[1]["gamma"] == choice["chosen"]
