"""Checkpoints from elsewhere are never executed, and a resume under other training params is refused."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import zipfile

import pytest
import torch
from torch import nn

from diffslam.config.training import OptimiserParams, TrainingParams
from diffslam.errors import DataError, ParamsError
from diffslam.train import checkpoint, fit, load_model_state, seed_everything


class _Payload:
    """Unpickling this object runs a shell command that creates `marker`."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


class _Tiny:
    def __init__(self):
        self.model = nn.Linear(1, 1)
        self.x = torch.linspace(-1, 1, 8)[:, None]

    def batches(self, slam, generator):
        return [torch.randperm(8, generator=generator)]

    def losses(self, batch, slam):
        terms = {"model": (self.model(self.x[batch]) - 2 * self.x[batch]).pow(2).mean()}
        if slam:
            terms["slam"] = self.model.bias.pow(2).sum()
        return terms


def _training(epochs=3, lr=0.05) -> TrainingParams:
    return TrainingParams(epochs=epochs, warmup_epochs=1, slam_every=1, gamma=0.5, batch_size=8,
                          optimiser=OptimiserParams(lr=lr, lr_step_epochs=2, lr_decay=0.5))


@pytest.mark.parametrize("name", [checkpoint.FINAL_MODEL, checkpoint.CHECKPOINT])
def test_a_crafted_pickle_is_refused_without_running_it(tmp_path, name):
    marker = tmp_path / "executed"
    torch.save({"state_dict": {}, "meta": _Payload(marker)}, tmp_path / name)
    with pytest.raises(DataError, match=f"{name}: not a readable checkpoint") as err:
        if name == checkpoint.FINAL_MODEL:
            load_model_state(tmp_path)
        else:
            fit(_Tiny(), _training(), tmp_path, seed=0, use_slam=True, resume=True)
    assert "\n" not in str(err.value)
    assert not marker.exists()
    # the same payload pickled plainly (no torch zip container) is refused too
    (tmp_path / "plain.pt").write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(DataError, match="plain.pt"):
        checkpoint.load(tmp_path / "plain.pt")
    assert not marker.exists()


def test_metadata_is_stored_as_json_text(tmp_path):
    path = checkpoint.save({"state_dict": {"w": torch.ones(2)}, "meta": {"name": "x", "sizes": [1, 2]}},
                           tmp_path / "model.pt")
    with zipfile.ZipFile(path) as z:
        pickled = z.read(next(n for n in z.namelist() if n.endswith("data.pkl")))
    assert json.dumps({"name": "x", "sizes": [1, 2]}).encode() in pickled
    state, meta = load_model_state(tmp_path)
    assert meta == {"name": "x", "sizes": [1, 2]} and torch.equal(state["w"], torch.ones(2))


def test_a_truncated_checkpoint_is_a_data_error(tmp_path):
    path = checkpoint.save({"state_dict": {"w": torch.ones(100)}, "meta": {}}, tmp_path / "model.pt")
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DataError, match="model.pt: not a readable checkpoint"):
        load_model_state(tmp_path)


@pytest.mark.parametrize(("changed", "key"), [(_training(lr=0.02), "training.optimiser.lr 0.05 (asked 0.02)"),
                                              (_training(epochs=5), "training.epochs 3 (asked 5)")])
def test_resume_with_other_training_params_is_refused_naming_the_key(tmp_path, changed, key):
    seed_everything(0)
    fit(_Tiny(), _training(), tmp_path, seed=0, use_slam=True)
    with pytest.raises(ParamsError, match=key.replace("(", r"\(").replace(")", r"\)")):
        fit(_Tiny(), changed, tmp_path, seed=0, use_slam=True, resume=True)
    fit(_Tiny(), _training(), tmp_path, seed=0, use_slam=True, resume=True)  # the same params still resume


def test_weights_of_another_model_version_are_a_data_error_naming_the_file(tmp_path):
    """A model.pt saved before a layer was renamed or resized: one line naming the file, not load_state_dict's."""
    model = nn.Sequential(nn.Linear(3, 4), nn.ReLU(), nn.Linear(4, 2))
    renamed = {f"old.{k}": v for k, v in model.state_dict().items()}
    with pytest.raises(DataError, match=r"run/model.pt: its weights do not fit this Sequential \(keys .* differ\)"):
        checkpoint.load_weights(model, renamed, tmp_path / "run" / "model.pt")
    resized = {**model.state_dict(), "2.weight": torch.zeros(5, 4)}
    with pytest.raises(DataError, match="tensor shapes differ"):
        checkpoint.load_weights(model, resized, "run/model.pt")
    checkpoint.load_weights(model, nn.Sequential(nn.Linear(3, 4), nn.ReLU(), nn.Linear(4, 2)).state_dict(), "x")


@pytest.mark.slow  # a second process that imports torch
def test_the_same_state_saved_by_two_processes_gives_the_same_bytes(tmp_path):
    """The file does not carry the writer's temporary name (which holds its process id): a training
    stage rerun gives a bit-identical model file."""
    state = {"model": nn.Linear(3, 2).state_dict(), "meta": {"seed": 0}}
    first = checkpoint.save(state, tmp_path / "a" / checkpoint.FINAL_MODEL)
    script = ("import sys, torch; from diffslam.train import checkpoint; "
              "checkpoint.save(torch.load(sys.argv[1], weights_only=True) | {'meta': {'seed': 0}}, sys.argv[2])")
    raw = {k: v for k, v in state.items() if k != "meta"}
    torch.save(raw, tmp_path / "raw.pt")
    second = tmp_path / "b" / checkpoint.FINAL_MODEL
    subprocess.run([sys.executable, "-c", script, str(tmp_path / "raw.pt"), str(second)], check=True)
    assert first.read_bytes() == second.read_bytes()
    with zipfile.ZipFile(first) as archive:
        assert all(name.startswith("archive/") for name in archive.namelist())
