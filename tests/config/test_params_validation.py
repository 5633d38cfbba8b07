"""check-params refuses a "slam" run without SLAM epochs and an unknown GndNet data set, naming the key."""

from __future__ import annotations

import sys

import pytest
import yaml

from diffslam.cli import main
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import load_params


def _check(tmp_path, monkeypatch, capsys, params: dict) -> tuple[int, str]:
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(params))
    monkeypatch.setattr(sys, "argv", ["diffslam", "check-params", str(tmp_path / "p.yaml")])
    with pytest.raises(SystemExit) as exit_info:
        main()
    return exit_info.value.code or 0, capsys.readouterr().err


@pytest.mark.parametrize(("section", "message"), [
    ({"training": {"epochs": 8, "warmup_epochs": 20}},
     "gndnet.training: warmup_epochs (20) + slam_every (3) >= epochs (8)"),
    ({"training": {"epochs": 8, "warmup_epochs": 8}}, "the slam variant would have no SLAM epoch"),
    # the only SLAM epoch would be the last one, which the trainer leaves model-only
    ({"training": {"epochs": 3, "warmup_epochs": 2, "slam_every": 1}}, "before its final, model-only epoch"),
    ({"dataset": "foo"}, "gndnet.dataset: unknown set 'foo' (known: carla64, ard16, kitti)"),
])
def test_check_params_refuses_naming_the_key(tmp_path, monkeypatch, capsys, section, message):
    code, err = _check(tmp_path, monkeypatch, capsys, {"gndnet": section})
    assert code == 2 and err.count("\n") == 1 and message in err and "p.yaml" in err


def test_valid_schedules_and_sets_pass(tmp_path):
    (tmp_path / "p.yaml").write_text(yaml.safe_dump({
        "gndnet": {"dataset": "carla64", "training": {"epochs": 4, "warmup_epochs": 2, "slam_every": 1}},
        # DSLR's stages 1 and 2 train without SLAM: they have no SLAM schedule to check
        "dslr": {"autoencoder": {"epochs": 2}}}))
    params = load_params(tmp_path / "p.yaml")
    assert params.gndnet.dataset == "carla64" and params.dslr.autoencoder.epochs == 2
    (tmp_path / "p.yaml").write_text(yaml.safe_dump({"gndnet": {"training": {"epochs": 1, "warmup_epochs": 1}}}))
    with pytest.raises(ParamsError, match="gndnet.training"):
        load_params(tmp_path / "p.yaml")
