"""`diffslam verify`: a workspace's results files against a commit's, each differing file named with its first
differing line, the timing files counted but not compared, a file the commit lacks named."""

import subprocess

import pytest

from diffslam.errors import DataError
from diffslam.results.verify import blob_id, first_difference, report_lines, verify


def _git(root, *args):
    subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True)


@pytest.fixture
def checkout(tmp_path):
    """A git repository holding a committed run: a table, a lock file, a report, a timing file, a figure."""
    _git(tmp_path, "init", "-q")
    files = {
        "tables/table1.csv": "variant,metric,mean\nbaseline,mse,0.25\nslam,mse,0.24\n",
        "dvc.lock": "schema: '2.0'\nstages:\n  train_gndnet@0:\n    outs:\n    - path: models/gndnet/slam/seed0\n"
                    "      md5: 1111.dir\n    - path: metrics/curves/gndnet/slam_seed0.csv\n      md5: 2222\n",
        "reports/overview.html": "<html>same</html>\n",
        "metrics/timings/gndnet/slam_seed0.csv": "epoch,seconds\n1,3.5\n",
        "reports/figures/sample.npz": "\x00\x01\x02\x03",
        "src/code.py": "x = 1\n",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    _git(tmp_path, "add", ".")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "run")
    return tmp_path


def test_an_identical_run_reproduces_all_but_the_timings_are_not_compared(checkout):
    (checkout / "metrics/timings/gndnet/slam_seed0.csv").write_text("epoch,seconds\n1,4.25\n")
    (checkout / "src/code.py").write_text("x = 2\n")  # not a results file
    result = verify(checkout)
    assert result.ok and sorted(result.reproduced) == ["dvc.lock", "reports/figures/sample.npz",
                                                      "reports/overview.html", "tables/table1.csv"]
    assert (result.timings, result.timings_changed) == (1, 1)
    assert report_lines(result)[-1] == "all reproduced: 4 of 4 committed results files bit for bit (HEAD)"


def test_a_changed_row_names_the_file_and_the_row(checkout):
    (checkout / "tables/table1.csv").write_text("variant,metric,mean\nbaseline,mse,0.25\nslam,mse,0.23\n")
    result = verify(checkout)
    assert not result.ok
    assert result.differ == {"tables/table1.csv": "line 3 (row 2): committed 'slam,mse,0.24', this run 'slam,mse,0.23'"}
    lines = report_lines(result)
    assert "DIFFERS: tables/table1.csv: line 3 (row 2)" in lines[0]
    assert lines[-1].startswith("NOT all reproduced: 3 of 4")


def test_a_changed_model_hash_names_its_stage_and_output(checkout):
    lock = (checkout / "dvc.lock").read_text().replace("1111.dir", "9999.dir")
    (checkout / "dvc.lock").write_text(lock)
    where = verify(checkout).differ["dvc.lock"]
    assert where.startswith("line 6 (stage train_gndnet@0, models/gndnet/slam/seed0)")


def test_missing_new_and_binary_files_are_named(checkout):
    (checkout / "reports/overview.html").unlink()
    (checkout / "metrics/extra.json").write_text("{}")
    (checkout / "reports/figures/sample.npz").write_bytes(b"\x00\x01\x09\x03")
    result = verify(checkout)
    assert result.missing == ["reports/overview.html"] and result.new == ["metrics/extra.json"]
    assert result.differ["reports/figures/sample.npz"].startswith("byte 2 ")


def test_first_difference_at_the_end_of_a_file():
    assert first_difference("t.csv", b"a\nb\n", b"a\n") == "line 2 (row 1): committed 'b', this run '<end of file>'"
    assert blob_id(b"") == "e69de29bb2d1d6434b8b29ae775ad8c2e48c5391"  # git's empty blob


def test_outside_a_git_checkout_the_error_is_one_line(tmp_path):
    with pytest.raises(DataError, match="git rev-parse"):
        verify(tmp_path)


def test_the_command_exits_1_and_names_the_file(checkout):
    from typer.testing import CliRunner

    from diffslam.cli import app

    (checkout / "tables/table1.csv").write_text("variant,metric,mean\n")
    result = CliRunner().invoke(app, ["verify", "--root", str(checkout)])
    assert result.exit_code == 1 and "DIFFERS: tables/table1.csv: line 2 (row 1)" in result.output
