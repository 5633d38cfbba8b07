"""The SLAM-branch figure and sentence of the table reports, and their section in the Table 1, 2 and 4 notebooks
(with the `slam_branch_path` parameter that the report stages pass)."""

from __future__ import annotations

import copy
import json
import shlex
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
import yaml
from helpers.range_data import PROJECTION, make_sequence

from diffslam.config.slam import IcpParams
from diffslam.errors import DataError
from diffslam.experiments.slam_branch.check import HEADING_TARGET_DEG, LENGTH_TARGET, check_record
from diffslam.experiments.slam_branch.figures import (
    load_slam_branch,
    plot_slam_branch,
    slam_branch_sentence,
)
from diffslam.experiments.slam_branch.outputs import BranchRecord

ROOT = Path(__file__).resolve().parents[3]
NOTEBOOKS = {"table1_gndnet": "gndnet", "table2_dslr": "dslr", "table4_ae": "ae"}
SECTION = "### The SLAM branch on the model's outputs"


@pytest.fixture(scope="module")
def result() -> dict:
    """A check result of the three models on the box street (outputs: AE's the targets, the others still)."""
    seq = make_sequence("s", 4)
    target = seq.static[..., :3]
    ones = (np.linalg.norm(target, axis=-1) > 0).astype(np.float32)
    still = np.repeat(target[:1], 4, axis=0)
    icp = IcpParams(association="projective")
    models = {model: check_record(BranchRecord(model, "toy", "09", f"models/{model}", points, target, ones, ones,
                                               seq.poses, PROJECTION, icp))
              for model, points in (("ae", target), ("dslr", still), ("gndnet", still))}
    return {"targets": {"length": LENGTH_TARGET, "heading_deg": HEADING_TARGET_DEG}, "frames": 4, "models": models}


def test_the_figure_draws_truth_targets_and_outputs_with_the_medians(result):
    fig = plot_slam_branch(result, "dslr")
    trajectories, length, heading = fig.axes
    assert [line.get_label() for line in trajectories.lines[1:]] == [
        "truth", "SLAM branch on targets", "SLAM branch on outputs"]
    truth = trajectories.lines[1].get_xydata()
    assert np.allclose(truth, np.array(result["models"]["dslr"]["trajectories"]["truth"])[:, :2])
    med = result["models"]["dslr"]["median"]
    assert f"outputs {100 * med['output']['length']:.1f} %" in length.get_title()
    assert f"targets {med['target']['heading_deg']:.2f}" in heading.get_title()
    assert len(length.lines) == 3 and len(length.lines[0].get_xydata()) == 3  # targets, outputs, the target line
    plt.close(fig)


def test_the_sentence_follows_the_numbers(result):
    text = slam_branch_sentence(result, "ae")
    assert "AE_lidar's reconstructions" in text and "first 4 scans of test sequence 09 (toy)" in text
    changed = copy.deepcopy(result)
    med = changed["models"]["dslr"]["median"]["output"]
    assert "length error of 100.0 % (target ≤ 20 %: not met)" in slam_branch_sentence(changed, "dslr")
    med["length"], med["heading_deg"] = 0.2, 0.51
    text = slam_branch_sentence(changed, "dslr")
    assert "20.0 % (target ≤ 20 %: met)" in text and "0.51° (target ≤ 0.5°: not met)" in text
    med["length"] = None
    assert "n/a (target ≤ 20 %: not measured)" in slam_branch_sentence(changed, "dslr")
    with pytest.raises(DataError, match="no model 'absent'"):
        slam_branch_sentence(result, "absent")


def test_load_names_a_bad_file(tmp_path, result):
    with pytest.raises(DataError, match="cannot read"):
        load_slam_branch(tmp_path / "absent.json")
    (tmp_path / "bad.json").write_text(json.dumps({"frames": 3}))
    with pytest.raises(DataError, match=r"bad\.json: not a SLAM-branch check"):
        load_slam_branch(tmp_path / "bad.json")
    (tmp_path / "good.json").write_text(json.dumps(result, allow_nan=False))
    assert load_slam_branch(tmp_path / "good.json") == result


def _report_parameters() -> dict[str, set[str]]:
    """The -p names each report stage of dvc.yaml passes, by notebook."""
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    out = {}
    for stage in stages.values():
        words = shlex.split(stage.get("cmd", "")) if isinstance(stage.get("cmd"), str) else []
        if words[:2] == ["diffslam", "report"]:
            out[words[2]] = {w.split("=")[0] for prev, w in zip(words, words[1:], strict=False) if prev == "-p"}
    return out


@pytest.mark.parametrize("name", sorted(NOTEBOOKS))
def test_each_table_report_shows_its_model_s_slam_branch(name, result, tmp_path):
    import nbformat  # here, not at the top: importing it builds jsonschema's IRI grammar (seconds)

    book = nbformat.read(ROOT / "notebooks" / f"{name}.ipynb", as_version=4)
    parameters = next(c for c in book.cells if "parameters" in c.metadata.get("tags", []))
    assert 'slam_branch_path = "metrics/slam_branch.json"' in parameters.source
    assert "slam_branch_path" in _report_parameters()[name]
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in book.cells if c.cell_type == "code")
    start = next(i for i, c in enumerate(book.cells) if c.source.startswith(SECTION))
    code = [c.source for c in book.cells[start + 1:] if c.cell_type == "code"]
    assert code and "verdict" not in code[0].lower() and " met" not in code[0]  # the sentence comes from the numbers
    (tmp_path / "check.json").write_text(json.dumps(result))
    shown: list = []
    namespace = {"slam_branch_path": str(tmp_path / "check.json"), "plt": plt, "display": shown.append,
                 "Markdown": str}
    for source in code:
        exec(compile(source, f"{name}.ipynb", "exec"), namespace)  # noqa: S102
    assert shown == [slam_branch_sentence(result, NOTEBOOKS[name])] and len(namespace["fig"].axes) == 3
    plt.close("all")
    missing = {**namespace, "slam_branch_path": str(tmp_path / "absent.json")}
    exec(compile(code[0], f"{name}.ipynb", "exec"), missing)  # noqa: S102
    assert len(shown) == 1
