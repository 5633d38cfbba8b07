"""`diffslam evaluate slam-branch`: one-line errors for bad options, and the JSON of tiny trained baselines."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from diffslam.cli import main
from diffslam.cli.experiment_commands import load_experiments
from diffslam.experiments.common.registry import get_experiment
from diffslam.experiments.slam_branch.check import HEADING_TARGET_DEG, LENGTH_TARGET


def _run(monkeypatch, capsys, *args) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["diffslam", *map(str, args)])
    with pytest.raises(SystemExit) as exit_info:
        main()
    out = capsys.readouterr()
    return exit_info.value.code or 0, out.out, out.err


def test_the_command_is_registered_in_the_evaluate_group():
    load_experiments()
    assert "slam-branch" in get_experiment("slam_branch").commands["evaluate"]


@pytest.mark.parametrize(("args", "message"), [
    (["--ae-run", "{tmp}/absent"], "diffslam: error: --ae-run: {tmp}/absent: no such run folder"),
    (["--gndnet-run", "{tmp}/absent"], "diffslam: error: --gndnet-run: {tmp}/absent: no such run folder"),
    (["--dslr-run", "{tmp}", "--frames", "1"], "diffslam: error: --frames: 1 scans give no step; give at least 2"),
    ([], "diffslam: error: give at least one of --gndnet-run, --dslr-run, --ae-run"),
])
def test_bad_options_give_one_line_naming_them(tmp_path, monkeypatch, capsys, args, message):
    args = [a.format(tmp=tmp_path) for a in args]
    code, out, err = _run(monkeypatch, capsys, "evaluate", "slam-branch", "--out", tmp_path / "x.json", *args)
    assert code == 2 and err.strip() == message.format(tmp=tmp_path) and "Traceback" not in err
    assert not (tmp_path / "x.json").exists()


@pytest.mark.slow  # tiny trained models (conftest.tiny_runs)
def test_the_json_holds_each_model_s_trajectories_errors_medians_and_verdicts(tiny_runs, tmp_path, monkeypatch,
                                                                              capsys):
    runs = tiny_runs.runs
    out = tmp_path / "metrics" / "slam_branch.json"
    code, printed, _ = _run(monkeypatch, capsys, "evaluate", "slam-branch", "--params", tiny_runs.params_path,
                            "--gndnet-run", runs["gndnet"], "--dslr-run", runs["dslr"], "--ae-run", runs["ae"],
                            "--frames", 5, "--out", out)
    assert code == 0
    result = json.loads(out.read_text())
    assert result["targets"] == {"length": LENGTH_TARGET, "heading_deg": HEADING_TARGET_DEG} and result["frames"] == 5
    assert set(result["models"]) == {"gndnet", "dslr", "ae"}
    for model, entry in result["models"].items():
        assert entry["run"] == str(runs[model]) and entry["frames"] == 5 and entry["sequence"] in printed
        assert f"{model} {entry['dataset']}/{entry['sequence']} (5 scans)" in printed
        assert set(entry["trajectories"]) == {"truth", "target", "output"}
        for path in entry["trajectories"].values():
            assert np.array(path, dtype=float).shape == (5, 3) and np.allclose(path[0], 0)
        assert len(entry["true_step_m"]) == 4
        for kind in ("output", "target"):
            steps = entry["steps"][kind]
            assert set(steps) == {"length", "heading_deg", "translation"} and all(len(v) == 4 for v in steps.values())
            median = entry["median"][kind]
            assert median["length"] == pytest.approx(float(np.median(steps["length"])))
            assert entry["met"][kind] == {"length": median["length"] <= LENGTH_TARGET,
                                          "heading": median["heading_deg"] <= HEADING_TARGET_DEG}
    assert result["models"]["ae"]["icp"]["association"] == "projective"  # range_images.slam's association
    gndnet_icp = result["models"]["gndnet"]["icp"]  # slam.icp from its run folder, with gndnet.slam's association
    assert (gndnet_icp["association"], gndnet_icp["window"]) == ("projective", 3)
    assert {e["icp"]["iterations"] for e in result["models"].values()} == {3}
    assert result["models"]["gndnet"]["dataset"] == "kitti" and result["models"]["dslr"]["dataset"] == "carla64"
