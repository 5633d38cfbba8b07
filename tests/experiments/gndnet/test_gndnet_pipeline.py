"""GndNet end to end on a tiny prepared set: the SLAM loss's gradient, batches, training, resume,
evaluation, Table 1 and the commands; the GndNet sample data when present."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import yaml
from helpers.gndnet_data import GRID, PROJECTION, tiny_sequence
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.config.slam import SlamParams
from diffslam.config.training import TrainingParams
from diffslam.data.benchmark import Sequence, save_sequence, write_meta
from diffslam.data.formats.gndnet import load_gndnet_frames
from diffslam.data.frame import GROUND, STATIC
from diffslam.errors import DataError
from diffslam.experiments.catalogue import Params
from diffslam.experiments.gndnet.config import GndNetGridParams, GndNetParams
from diffslam.experiments.gndnet.evaluation import evaluate_frames, summarise
from diffslam.experiments.gndnet.frames import frames_from_sequence, make_frame, model_grid, pillar_batch
from diffslam.experiments.gndnet.pipeline import (
    build_task,
    evaluate_gndnet,
    gndnet_splits,
    open_gndnet_set,
    slam_gradient_check,
    train_gndnet,
    write_table1,
)
from diffslam.experiments.gndnet.task import GndNetTask
from diffslam.models.gndnet import GndNet
from diffslam.results.records import COLUMNS
from diffslam.train import load_model_state, resolve_device, seed_everything

SAMPLE = Path(__file__).resolve().parents[4] / "shared" / "data" / "gndnet-sample"
TINY_GRID = GndNetGridParams(x_min=-8, x_max=8, y_min=-8, y_max=8, z_min=-4, z_max=3)


def _gndnet(**training) -> GndNetParams:
    defaults = {"epochs": 3, "warmup_epochs": 1, "slam_every": 1, "batch_size": 2}
    return GndNetParams(grid=TINY_GRID, seeds=[0, 1], frame_step=1, val_sequences=["03"],
                        model={"pillar_channels": 4, "widths": [4, 8]},
                        slam={"window": 3, "row_stride": 1, "col_stride": 2},
                        training=TrainingParams(**{**defaults, **training}))


def _task(selection: str = "soft") -> GndNetTask:
    params = GndNetParams.model_validate({**_gndnet().model_dump(), "selection": {"mode": selection}})
    frames = frames_from_sequence(tiny_sequence(frames=6), GRID, params.grid, 1)
    seed_everything(0)
    return GndNetTask(params, SlamParams(icp={"iterations": 4}), frames, [(0, 3), (3, 6)], PROJECTION)


@pytest.mark.parametrize("selection", ["soft", "hard"])
def test_slam_loss_alone_reaches_the_elevation_head_only_with_soft_selection(selection):
    task = _task(selection)
    batch = task.batches(True, torch.Generator().manual_seed(0))[0]
    pred = task.predict([task.frames[i] for i in batch])
    loss = task.slam_term(batch, pred)
    assert torch.isfinite(loss) and float(loss.detach()) > 0
    (grad,) = torch.autograd.grad(loss, task.model.head.weight)
    if selection == "soft":
        assert float(grad.abs().sum()) > 0
    else:
        assert torch.equal(grad, torch.zeros_like(grad))


def test_reference_trajectories_are_cached_on_disk_and_give_the_same_loss(tmp_path, monkeypatch):
    import diffslam.experiments.gndnet.task as task_module

    lazy = _task()
    batch = lazy.batches(True, torch.Generator().manual_seed(0))[0]
    pred = lazy.predict([lazy.frames[i] for i in batch]).detach()
    expected = lazy.slam_term(batch, pred)
    path = tmp_path / "references.npz"
    cached = _task()
    cached.prepare_references(path)
    assert path.is_file() and sorted(cached._reference) == [0, 3]
    prepared = cached.slam_term(batch, pred)  # all windows in one batched call: the same to rounding
    assert torch.allclose(prepared, expected, rtol=1e-4, atol=1e-6)
    calls = []
    monkeypatch.setattr(task_module, "odometry", lambda *a, **k: calls.append(1) or task_module.odometry(*a, **k))
    again = _task()
    again.prepare_references(path)  # read back: no odometry on the targets
    assert calls == [] and torch.equal(again.slam_term(batch, pred), prepared)
    changed = _task()
    changed.frames[0].points[:, 2] += 0.5
    assert changed.references_fingerprint() != again.references_fingerprint()


def test_slam_batches_are_contiguous_windows_inside_sequences():
    task = _task()
    windows = task.batches(True, torch.Generator().manual_seed(3))
    assert sorted(map(tuple, windows)) == [(0, 1, 2), (3, 4, 5)]
    frames = task.batches(False, torch.Generator().manual_seed(3))
    assert sorted(i for b in frames for i in b) == list(range(6)) and max(map(len, frames)) == 2


def _write_set(root: Path) -> None:
    set_dir = root / "kitti"
    names = {"train": ["00", "02", "03"], "test": ["01"]}
    for i, name in enumerate(names["train"] + names["test"]):
        seq = tiny_sequence(name, frames=6, seed=i)
        save_sequence(set_dir / f"{name}.npz", Sequence(name, seq.dynamic, seq.dynamic, seq.labels, seq.poses,
                                                        seq.elevation))
    write_meta(set_dir, {"source": "synthetic", "sensor": {"elevation_deg": list(PROJECTION.elevation_deg),
                                                           "width": PROJECTION.width},
                         "grid": {"x_min": GRID.x_min, "x_max": GRID.x_max, "y_min": GRID.y_min,
                                  "y_max": GRID.y_max, "cell": GRID.cell},
                         "splits": names, "frames": {n: 6 for n in names["train"] + names["test"]}})


def sections(params: Params) -> tuple:
    """What the `gndnet` commands unpack from `params` for training, gamma selection and the gradient check."""
    return params.gndnet, params.slam, params.runtime, params.data.root


@pytest.fixture(scope="module")
def tiny_params(tmp_path_factory) -> Params:
    root = tmp_path_factory.mktemp("bench")
    _write_set(root)
    gndnet = _gndnet()
    return Params.model_validate({"data": {"root": str(root)}, "gndnet": gndnet.model_dump(),
                                  "slam": {"icp": {"iterations": 3}}})


@pytest.mark.slow
def test_train_evaluate_and_table1(tiny_params, tmp_path):
    files = []
    for variant in ("baseline", "slam"):
        for seed in (0, 1):
            run = tmp_path / variant / f"seed{seed}"
            result = train_gndnet(*sections(tiny_params), variant, seed, run,
                                  curves_path=tmp_path / f"{variant}{seed}.csv")
            assert result.curves["slam"].tolist() == ([0, 1, 0] if variant == "slam" else [0, 0, 0])  # last: model only
            out = evaluate_gndnet(tiny_params.gndnet, tiny_params.runtime, tiny_params.data.root, run,
                                  tmp_path / f"{variant}_seed{seed}.json")
            assert out["metrics"]["frames"] == 6 and out["data"]["source"] == "synthetic"
            assert 0 <= out["metrics"]["miou"] <= 1 and out["metrics"]["mse"] >= 0
            files.append(tmp_path / f"{variant}_seed{seed}.json")
    table = write_table1(files, tmp_path / "table1.csv", tmp_path / "records.csv")
    assert list(pd.read_csv(tmp_path / "table1.csv").columns) == COLUMNS
    assert set(table["metric"]) == {"mse", "miou", "precision", "recall", "frames"}
    assert (table["n_seeds"] == 2).all() and table["paper"].notna().all()
    frames = table[(table["metric"] == "frames") & (table["variant"] == "slam")]
    assert float(frames["mean"].iloc[0]) == 6 and float(frames["paper"].iloc[0]) == 6554
    assert len(pd.read_csv(tmp_path / "records.csv")) == 20


def test_slam_gradient_check_reports_zero_only_for_hard_selection(tiny_params, tmp_path):
    result = slam_gradient_check(*sections(tiny_params), windows=1, out_json=tmp_path / "grad.json")
    assert result["selection"]["soft"]["grad_norm_mean"] > 0
    assert result["selection"]["hard"]["grad_norm_mean"] == 0
    assert json.loads((tmp_path / "grad.json").read_text())["data"]["set"] == "kitti"


@pytest.mark.slow
def test_gndnet_resume_is_identical_to_an_uninterrupted_run(tiny_params, tmp_path, monkeypatch):
    straight = train_gndnet(*sections(tiny_params), "slam", 0, tmp_path / "a").curves
    original = GndNetTask.batches
    calls = {"n": 0}

    def killed_in_epoch_3(self, slam, generator):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt("simulated kill")
        return original(self, slam, generator)

    monkeypatch.setattr(GndNetTask, "batches", killed_in_epoch_3)
    with pytest.raises(KeyboardInterrupt):
        train_gndnet(*sections(tiny_params), "slam", 0, tmp_path / "b")
    monkeypatch.setattr(GndNetTask, "batches", original)
    resumed = train_gndnet(*sections(tiny_params), "slam", 0, tmp_path / "b", resume=True).curves
    a = torch.load(tmp_path / "a" / "model.pt", weights_only=False)["state_dict"]
    b = torch.load(tmp_path / "b" / "model.pt", weights_only=False)["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    cols = ["loss_total", "loss_model", "loss_slam"]
    pd.testing.assert_frame_equal(straight[cols], resumed[cols])


@pytest.mark.slow
def test_commands_train_evaluate_table1(tiny_params, tmp_path):
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(tiny_params.model_dump()))
    runner = CliRunner()
    run = tmp_path / "run"
    res = runner.invoke(app, ["train", "gndnet", "--variant", "baseline", "--seed", "0", "--out", str(run),
                              "--curves", str(run / "curves.csv"), "--gamma", str(tmp_path / "none.json"),
                              "--params", str(params_file)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["evaluate", "gndnet", "--run", str(run), "--out", str(tmp_path / "baseline_seed0.json"),
                              "--params", str(params_file)])
    assert res.exit_code == 0 and "miou=" in res.output, res.output
    table1 = ["table", "gndnet", "--metrics-dir", str(tmp_path), "--out", str(tmp_path / "t.csv"),
              "--records", str(tmp_path / "r.csv"), "--params", str(params_file)]
    res = runner.invoke(app, table1)
    assert res.exit_code != 0 and "baseline_seed1.json" in str(res.exception)  # the other runs are missing
    result = json.loads((tmp_path / "baseline_seed0.json").read_text())
    for variant, seed in (("baseline", 1), ("slam", 0), ("slam", 1)):
        (tmp_path / f"{variant}_seed{seed}.json").write_text(json.dumps({**result, "variant": variant, "seed": seed}))
    res = runner.invoke(app, table1)
    assert res.exit_code == 0, res.output
    assert set(pd.read_csv(tmp_path / "t.csv")["variant"]) == {"baseline", "slam"}
    res = runner.invoke(app, ["train", "gndnet", "--variant", "other", "--seed", "0", "--out", str(run),
                              "--curves", str(run / "curves.csv"), "--gamma", str(tmp_path / "none.json"),
                              "--params", str(params_file)])
    assert res.exit_code != 0


@pytest.mark.skipif(not SAMPLE.is_dir(), reason="GndNet sample data not present")
def test_forward_and_metrics_on_the_gndnet_sample():
    grid = GndNetGridParams(x_min=-50, x_max=50, y_min=-50, y_max=50, z_min=-4, z_max=4)  # GndNet's own grid
    frames = []
    for f in load_gndnet_frames(SAMPLE, limit=2):
        # the sample has no per-point labels: label points by the published elevation (ground within tau)
        ix, iy, inside = model_grid(grid).cell_index(f.points)
        h = np.where(inside, f.elevation[ix.clip(0, 99), iy.clip(0, 99)], np.nan)
        labels = np.where(f.points[:, 2] <= h + 0.2, GROUND, STATIC).astype(np.int8)
        frames.append(make_frame(f.points, labels, f.elevation, grid, None, f.source))
    seed_everything(0)
    model = GndNet(GndNetParams().model).eval()
    with torch.no_grad():
        pred = model(pillar_batch(frames, grid))
    assert pred.shape == (2, 100, 100) and torch.isfinite(pred).all()
    spec = model_grid(grid)
    truth = summarise(evaluate_frames(lambda fs: torch.stack([f.elevation for f in fs]), frames, spec, 0.2))
    assert truth["mse"] == 0 and truth["miou"] > 0.99 and truth["frames"] == 2
    untrained = summarise(evaluate_frames(lambda fs: model(pillar_batch(fs, grid)), frames, spec, 0.2))
    assert untrained["mse"] > 0 and 0 <= untrained["miou"] <= 1
    ground_share = np.mean([float((f.labels == GROUND).float().mean()) for f in frames])
    assert 0.3 < ground_share < 0.9  # the sample's elevation grid matches its ground points


def test_reference_rows_score_under_the_gndnet_protocol_with_one_seed(tiny_params, tmp_path):
    from diffslam.experiments.gndnet.references import gndnet_reference_records

    refs = gndnet_reference_records(tiny_params.gndnet, tiny_params.data.root)
    assert set(refs["variant"]) == {"constant_elevation", "ransac_plane"} and (refs["seed"] == 0).all()
    by = refs.set_index(["variant", "metric"])["value"]
    for variant in ("constant_elevation", "ransac_plane"):
        assert by[variant, "frames"] == 6 and by[variant, "mse"] >= 0 and 0 <= by[variant, "miou"] <= 1
    files = []
    for seed in (0, 1):
        metrics = {"mse": 0.1 + seed, "miou": 0.9, "precision": 0.9, "recall": 0.9, "frames": 6}
        files.append(tmp_path / f"baseline_seed{seed}.json")
        files[-1].write_text(json.dumps({"variant": "baseline", "seed": seed, "metrics": metrics}))
    table = write_table1(files, tmp_path / "table1.csv", tmp_path / "records.csv", refs)
    counts = table.groupby("variant")["n_seeds"].unique()
    assert counts["baseline"].tolist() == [2]
    assert counts["constant_elevation"].tolist() == counts["ransac_plane"].tolist() == [1]


def test_validation_sequences_are_held_out_of_training_for_every_variant(tiny_params):
    bset = open_gndnet_set(tiny_params.gndnet, tiny_params.data.root)
    splits = gndnet_splits(bset, tiny_params.gndnet)
    assert splits == {"train": ["00", "02"], "val": ["03"], "test": ["01"]}
    task, _ = build_task(tiny_params.gndnet, tiny_params.slam, tiny_params.data.root,
                         resolve_device(tiny_params.runtime))
    trained_on = {f.source.split("/")[0] for f in task.frames}
    assert trained_on == {"00", "02"} and not trained_on & set(splits["val"])
    for bad in (["09"], ["00", "02", "03"]):  # not in the train split; nothing left to train on
        with pytest.raises(DataError, match="val_sequences"):
            gndnet_splits(bset, tiny_params.gndnet.model_copy(update={"val_sequences": bad}))


@pytest.mark.slow
def test_gamma_command_writes_the_choice_and_the_slam_stage_reads_it(tiny_params, tmp_path):
    training = tiny_params.gndnet.training.model_copy(update={"gamma": "auto", "gamma_grid": [0.001, 1.0]})
    params = tiny_params.model_copy(update={"gndnet": tiny_params.gndnet.model_copy(update={"training": training})})
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(params.model_dump()))
    runner = CliRunner()
    choice_file = tmp_path / "gamma" / "gndnet.json"
    res = runner.invoke(app, ["train", "gndnet-gamma", "--out", str(choice_file), "--params", str(params_file)])
    assert res.exit_code == 0, res.output
    choice = json.loads(choice_file.read_text())
    assert choice["metric_name"] == "mse" and len(choice["metric"]) == 3  # with the decade beyond the edge
    assert choice["grid"] == sorted([0.001, 1.0, choice["extension"]]) and choice["extension"] in (0.0001, 10.0)
    assert all(np.isfinite(choice["metric"])) and choice["chosen"] == choice["grid"][int(np.argmin(choice["metric"]))]
    metas = {}
    for variant in ("baseline", "slam"):
        run = tmp_path / variant
        res = runner.invoke(app, ["train", "gndnet", "--variant", variant, "--seed", "0", "--out", str(run),
                                  "--curves", str(run / "curves.csv"), "--gamma", str(choice_file),
                                  "--params", str(params_file)])
        assert res.exit_code == 0, res.output
        metas[variant] = load_model_state(run)[1]
    assert metas["slam"]["gamma"] == choice["chosen"]  # gamma: auto resolved from the stage's file
    for key in ("checkpoint_rule", "selected_epoch"):  # one checkpoint rule for both variants
        assert metas["baseline"][key] == metas["slam"][key]
    assert metas["slam"]["selected_epoch"] == training.epochs and metas["slam"]["checkpoint_rule"] == "final epoch"
    res = runner.invoke(app, ["train", "gndnet", "--variant", "slam", "--seed", "0", "--out", str(tmp_path / "x"),
                              "--curves", str(tmp_path / "x.csv"), "--gamma", str(tmp_path / "missing.json"),
                              "--params", str(params_file)])
    assert res.exit_code != 0 and "missing.json" in (res.output + str(res.exception))


def _untrained_run(params: Params, folder: Path, poison) -> Path:
    """A run folder holding an untrained GndNet's `model.pt`, its state changed by `poison(state)` first."""
    from diffslam.train import checkpoint

    state = GndNet(params.gndnet.model).state_dict()
    poison(state)
    checkpoint.save({"state_dict": state, "meta": {"model": "gndnet", "variant": "baseline", "seed": 0,
                                                   "gndnet": params.gndnet.model_dump(), "data": {},
                                                   "train_frames": 0}}, folder / "model.pt")
    return folder


def test_evaluation_refuses_a_diverged_model_and_writes_no_metrics(tiny_params, tmp_path, monkeypatch):
    def nan_weight(state):
        next(v for v in state.values() if v.is_floating_point()).view(-1)[0] = float("nan")

    run = _untrained_run(tiny_params, tmp_path / "nan", nan_weight)
    with pytest.raises(DataError, match="model.pt: tensor '.*' holds 1 NaN or inf value"):
        evaluate_gndnet(tiny_params.gndnet, tiny_params.runtime, tiny_params.data.root, run, tmp_path / "m.json")
    run = _untrained_run(tiny_params, tmp_path / "finite", lambda state: None)
    monkeypatch.setattr(GndNet, "forward", lambda self, batch: torch.full((1, 4, 4), float("inf")))
    with pytest.raises(DataError, match="finite: the model predicts NaN or inf elevation"):
        evaluate_gndnet(tiny_params.gndnet, tiny_params.runtime, tiny_params.data.root, run, tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()
