"""Hostile or careless input through the command line: each case gets one `diffslam: error:` line naming the file,
key or value and exit status 2, never a traceback, a silent default or a silently wrong result."""

from __future__ import annotations

import contextlib
import io
import json
import struct
import sys
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
import torch

from diffslam.atomic import write_json
from diffslam.cli import main
from diffslam.errors import DataError
from diffslam.train.checkpoint import load_weights


def cli(*args) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `diffslam ARGS` run in this process through `main`."""
    out, err = io.StringIO(), io.StringIO()
    with mock.patch.object(sys, "argv", ["diffslam", *map(str, args)]), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        try:
            main()
            code = 0
        except SystemExit as stop:
            code = stop.code or 0
    return code, out.getvalue(), err.getvalue()


def refused(*args) -> str:
    """The one error line of a command that must exit 2."""
    code, _, err = cli(*args)
    lines = [line for line in err.splitlines() if line.startswith("diffslam: error:")]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, (code, err)
    return lines[0]


# --- parameters -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "key"), [
    ("gndnet:\n  training:\n    gamma: .nan\n", "gndnet.training.gamma: must be a finite number, got nan"),
    ("gndnet:\n  training:\n    gamma: .inf\n", "gndnet.training.gamma: must be a finite number, got inf"),
    ("gndnet:\n  training:\n    optimiser: {lr: .inf}\n", "gndnet.training.optimiser.lr: must be a finite"),
    ("gndnet:\n  training:\n    gamma_grid: [0.1, .nan]\n", "gndnet.training.gamma_grid.1: must be a finite"),
    ("data:\n  carla64:\n    sensor: {fov_up_deg: .nan}\n", "data.carla64.sensor.fov_up_deg: must be a finite"),
    ("data:\n  seed: -5\n", "data.seed"),
    ("data:\n  carla64:\n    splits: {train: ['00', '01'], test: ['01']}\n    frames: {train: 2, test: 2}\n",
     "sequence '01' is in both 'train' and 'test'"),
    ("data:\n  carla64:\n    splits: {train: ['../../escaped']}\n    frames: {train: 2}\n",
     "'../../escaped' is not a plain name"),
    ("data:\n  seed: 1\n  root: x\n  seed: 2\n", "line 4: duplicate key 'seed' (first given on line 2)"),
])
def test_bad_params_are_refused_naming_the_key(tmp_path, text, key):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    line = refused("check-params", path)
    assert str(path) in line and key in line


def test_a_params_file_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_bytes(b"data:\n  root: \xff\xfe\n")
    assert "not UTF-8 text" in refused("check-params", path)


LAUGHS = "".join(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 10))
"""A billion laughs: nine levels of nine aliases of the level below, 9^9 (387 million) strings once expanded."""


@pytest.mark.parametrize("command", ["check-params", "profile", "prepare", "register"])
def test_a_billion_laughs_params_file_is_refused_by_every_reader(tmp_path, command):
    """Refused quickly, before anything walks the expanded document (`profile apply` expanded it for minutes)."""
    import time

    path = tmp_path / "p.yaml"
    path.write_text("runtime:\n  cpu_isa: avx2\nl0: &l0 lol\n" + LAUGHS)
    np.save(tmp_path / "a.npy", _room())
    args = {"check-params": [path], "profile": ["apply", "smoke", "--params", path],
            "prepare": ["-p", path, "--stats-out", tmp_path / "s.json"],
            "register": [tmp_path / "a.npy", tmp_path / "a.npy", "-p", path]}[command]
    before = path.read_bytes()
    start = time.perf_counter()
    line = refused(command, *args)
    assert f"{path}: its aliases expand to more than 100000 values" in line
    assert time.perf_counter() - start < 10 and path.read_bytes() == before


def test_a_self_referring_alias_is_refused(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("data:\n  root: x\nloop: &a [1, *a]\n")
    assert f"{path}: line 3: an alias refers to the node that holds it" in refused("check-params", path)


def test_aliases_within_the_limit_still_load(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("data:\n  carla64:\n    sensor: &s {beams: 8, width: 64}\n  ard16:\n    sensor: *s\n"
                    "  kitti:\n    sensor:\n      <<: *s\n      beams: 16\n")
    assert cli("check-params", path)[0] == 0
    from diffslam.experiments.catalogue import load_params

    data = load_params(path).data
    assert (data.ard16.sensor.width, data.kitti.sensor.width, data.kitti.sensor.beams) == (64, 64, 16)


@pytest.mark.parametrize(("key", "kind"), [("? [cpu_isa]\n  : avx2", "list"), ("? {cpu_isa: 1}\n  : avx2", "mapping")])
@pytest.mark.parametrize("command", ["check-params", "odometry", "profile"])
def test_a_key_that_is_a_list_or_mapping_is_refused_naming_file_and_line(tmp_path, key, kind, command):
    path = tmp_path / "p.yaml"
    path.write_text(f"data:\n  root: x\nruntime:\n  {key}\n")
    np.save(tmp_path / "a.npy", _room())
    np.save(tmp_path / "b.npy", _room(0.2))
    args = {"check-params": [path], "odometry": [tmp_path, "-o", tmp_path / "poses.txt", "-p", path],
            "profile": ["apply", "smoke", "--params", path]}[command]
    assert f"{path}: line 4: a key must be a plain name, not a {kind}" in refused(command, *args)


@pytest.mark.parametrize("value", ["true", "1.0", "0", "'2'"])
def test_runtime_threads_has_one_rule_for_check_params_and_every_command(tmp_path, value):
    """`check-params` said ok to `threads: true` and `1.0`, which the CPU pin (every other command) refused."""
    path = tmp_path / "p.yaml"
    path.write_text(f"runtime:\n  threads: {value}\n")
    expected = f"runtime.threads: {yaml_value(value)!r} is not null or a whole number >= 1"
    np.save(tmp_path / "a.npy", _room())
    np.save(tmp_path / "b.npy", _room(0.2))
    assert expected in refused("check-params", path)
    assert expected in refused("odometry", tmp_path, "-o", tmp_path / "poses.txt", "-p", path)


def yaml_value(text: str) -> object:
    import yaml

    return yaml.safe_load(text)


@pytest.mark.parametrize(("text", "message"), [
    ("data:\n  carla64:\n    sensor: {min_range: 1000}\n",
     "data.carla64.sensor: min_range (1000) must be smaller than max_range (80)"),
    ("data:\n  ard16:\n    sensor: {fov_up_deg: 1000}\n", "data.ard16.sensor.fov_up_deg: Input should be less than"),
    ("data:\n  kitti:\n    sensor: {fov_down_deg: -95.0}\n", "data.kitti.sensor.fov_down_deg: Input should be"),
    ("data:\n  carla64:\n    sensor: {max_range: 1.0e+30}\n", "data.carla64.sensor.max_range: Input should be less"),
    ("data:\n  carla64:\n    sensor: {width: 100000000}\n", "64 x 100000000 = 6400000000 pixels per sweep, more than"),
    ("data:\n  grid: {x_min: 50.0, x_max: 50.0}\n", "data.grid: x_min (50) must be smaller than x_max (50)"),
    ("data:\n  grid: {y_min: 60.0}\n", "data.grid: y_min (60) must be smaller than y_max (50)"),
    ("data:\n  grid: {cell: 0.0001}\n", "data.grid: cell (0.0001) gives 1000000 x 1000000 = 1000000000000 cells"),
    ("data:\n  grid: {cell: 500.0}\n", "data.grid: cell (500) is larger than the grid (100 x 100 m)"),
    ("gndnet:\n  grid: {cell: 0.0001}\n", "gndnet.grid: cell (0.0001) gives 400000 x 400000"),
    ("data:\n  terrain: {hill_wavelength_m: [0, 0]}\n", "data.terrain.hill_wavelength_m: the low end 0 must be > 0"),
    ("data:\n  terrain: {bump_wavelength_m: [20, 6]}\n", "the low end (20) must be at most the high end (6)"),
    ("data:\n  roadside: {bank_wavelength_m: [0, 10]}\n", "data.roadside.bank_wavelength_m: the low end 0 must be > 0"),
    ("data:\n  scene: {lead_gap_m: [-1, 4]}\n", "data.scene.lead_gap_m: the low end -1 must be >= 0"),
    ("data:\n  ego: {speed_range: [-6, 12]}\n", "data.ego.speed_range: the low end -6 must be >= 0"),
    ("data:\n  ego: {rate_hz: 1.0e-9}\n", "data: carla64: a sequence of split 'slam' would hold about"),
    ("data:\n  carla64:\n    frames: {train: 20, val: 40, test: 40, slam: 10000000}\n",
     "carla64.frames.slam 10000000 x carla64.sensor.beams x width 64 x 512"),
])
@pytest.mark.parametrize("command", ["check-params", "prepare"])
def test_values_the_simulator_cannot_use_are_refused_naming_the_key(tmp_path, text, message, command):
    """Cross-field rules (min < max, angles within +-90 degrees, a grid with cells) and bounds (a sequence's arrays
    estimated before any is allocated): `check-params` said ok, `prepare` built empty sweeps or died allocating."""
    path = tmp_path / "p.yaml"
    path.write_text(f"{text}runtime:\n  cpu_isa: avx2\n".replace("data:\n", f"data:\n  root: {tmp_path / 'b'}\n", 1))
    args = [path] if command == "check-params" else ["-p", path, "--stats-out", tmp_path / "s.json"]
    line = refused(command, *args)
    assert f"{path}: " in line and message in line
    assert not (tmp_path / "b").exists()


# --- scans ------------------------------------------------------------------------------------------------------

def _ply_with_list(path: Path, n: int, keep: float) -> None:
    header = (b"ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
              b"property float z\nproperty list uchar int idx\nend_header\n" % n)
    body = b"".join(struct.pack("<fffBii", i, i % 3, i % 5, 2, 1, 2) for i in range(n))
    path.write_bytes(header + body[: int(len(body) * keep)])


def test_a_truncated_ply_with_a_list_property_is_refused(tmp_path):
    _ply_with_list(tmp_path / "cut.ply", 40, 0.5)
    _ply_with_list(tmp_path / "whole.ply", 40, 1.0)
    assert "truncated .ply: the file ends in vertex 20 of 40" in refused("chamfer", tmp_path / "cut.ply",
                                                                         tmp_path / "whole.ply")
    code, out, _ = cli("chamfer", tmp_path / "whole.ply", tmp_path / "whole.ply")
    assert code == 0 and float(out) == 0.0


@pytest.mark.parametrize("suffix", [".bin", ".pcd", ".ply", ".npy"])
def test_a_huge_sparse_scan_is_refused_before_it_is_read(tmp_path, suffix, monkeypatch):
    """A 1 GB sparse file: refused from its size or header, without reading it (read_bytes would take seconds)."""
    path = tmp_path / f"huge{suffix}"
    header = {".bin": b"", ".pcd": b"", ".npy": b"",
              ".ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 80000000\nproperty float x\n"
                      b"property float y\nproperty float z\nend_header\n"}[suffix]
    if suffix == ".npy":
        np.lib.format.write_array_header_1_0(open(path, "wb"), {"descr": "<f4", "fortran_order": False,
                                                                "shape": (80_000_000, 4)})
    else:
        path.write_bytes(header)
    with open(path, "r+b") as fh:
        fh.truncate(1 << 30)
    monkeypatch.setattr(Path, "read_bytes", lambda self: pytest.fail(f"{self} read whole"))
    line = refused("chamfer", path, path)
    assert line.startswith(f"diffslam: error: {path}: ")
    assert ("more than the maximum of 10000000" in line) or ("no 'DATA' line within 65536 bytes" in line)
    assert "not a readable" not in line


def test_the_scan_size_limit_is_overridable(tmp_path, monkeypatch):
    scan = np.random.default_rng(0).normal(size=(50, 4)).astype(np.float32)
    scan.tofile(tmp_path / "s.bin")
    monkeypatch.setenv("DIFFSLAM_MAX_SCAN_POINTS", "49")
    assert "50 points, more than the maximum of 49" in refused("chamfer", tmp_path / "s.bin", tmp_path / "s.bin")
    monkeypatch.setenv("DIFFSLAM_MAX_SCAN_POINTS", "50")
    assert cli("chamfer", tmp_path / "s.bin", tmp_path / "s.bin")[0] == 0
    monkeypatch.setenv("DIFFSLAM_MAX_SCAN_POINTS", "many")
    assert "DIFFSLAM_MAX_SCAN_POINTS='many'" in refused("chamfer", tmp_path / "s.bin", tmp_path / "s.bin")


@pytest.mark.parametrize("value", ["\u00b2", "-1", "abc", "0", "1e6"])
@pytest.mark.parametrize("suffix", [".bin", ".npy", ".ply", ".pcd"])
def test_a_bad_scan_size_limit_is_one_line_naming_the_variable_not_the_file(tmp_path, monkeypatch, value, suffix):
    """'²' passed `str.isdigit` and failed `int` (a traceback); for `.npy` the good scan was blamed."""
    import open3d as o3d

    path = tmp_path / f"s{suffix}"
    points = _room()
    if suffix == ".bin":
        np.c_[points, np.zeros(len(points), np.float32)].tofile(path)
    elif suffix == ".npy":
        np.save(path, points)
    else:
        o3d.io.write_point_cloud(str(path), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points)))
    assert cli("chamfer", path, path)[0] == 0
    monkeypatch.setenv("DIFFSLAM_MAX_SCAN_POINTS", value)
    line = refused("chamfer", path, path)
    assert line == f"diffslam: error: DIFFSLAM_MAX_SCAN_POINTS={value!r}: expected a positive whole number of points"


def test_a_sparse_npy_whose_header_announces_a_huge_row_is_refused_before_it_is_read(tmp_path, monkeypatch):
    """Only the first dimension was checked: a (1, 400000000) header's file was read whole (30 s, 2 GB)."""
    path = tmp_path / "wide.npy"
    with open(path, "wb") as fh:
        np.lib.format.write_array_header_1_0(fh, {"descr": "<f4", "fortran_order": False, "shape": (1, 400_000_000)})
        fh.truncate(fh.tell() + 1_600_000_000)
    monkeypatch.setattr(np, "load", lambda *a, **k: pytest.fail("read whole"))
    line = refused("chamfer", path, path)
    assert f"{path}: the .npy header announces shape (1, 400000000), 400000000 values, more than the maximum" in line


def test_a_pcd_whose_points_are_not_width_by_height_is_refused(tmp_path):
    rows = "\n".join("1 2 3" for _ in range(6))
    (tmp_path / "c.pcd").write_text("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
                                    f"HEIGHT 1\nPOINTS 6\nDATA ascii\n{rows}\n")
    line = refused("chamfer", tmp_path / "c.pcd", tmp_path / "c.pcd")
    assert "c.pcd: PCD header's POINTS 6 is not WIDTH x HEIGHT = 3" in line


# --- models and metrics -----------------------------------------------------------------------------------------

def test_weights_holding_nan_are_refused_naming_the_tensor():
    model = torch.nn.Linear(2, 2)
    state = {k: v.clone() for k, v in model.state_dict().items()}
    state["weight"][0, 1] = float("nan")
    with pytest.raises(DataError, match=r"model.pt: tensor 'weight' holds 1 NaN or inf value\(s\) of 4"):
        load_weights(model, state, "run/model.pt")


def test_metrics_json_never_holds_a_bare_nan(tmp_path):
    write_json(tmp_path / "m.json", {"mse": float("nan"), "per": [np.float32("inf"), 1.5], "n": np.int64(3)})
    text = (tmp_path / "m.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"mse": None, "per": [None, 1.5], "n": 3}


# --- odometry commands ------------------------------------------------------------------------------------------

def _room(shift: float = 0.0) -> np.ndarray:
    """Points on a floor and two walls (a cloud ICP can register), moved `shift` metres along x."""
    u = np.random.default_rng(0).uniform(size=(3, 150, 2))
    floor = np.c_[u[0] * 10 - 5, np.full(150, -1.5)]
    wall_x = np.c_[np.full(150, 6.0), u[1, :, 0] * 10 - 5, u[1, :, 1] * 3 - 1.5]
    wall_y = np.c_[u[2, :, 0] * 10 - 5, np.full(150, -5.0), u[2, :, 1] * 3 - 1.5]
    return (np.vstack((floor, wall_x, wall_y)) + [shift, 0, 0]).astype(np.float32)


def test_register_without_overlap_fails_with_the_correspondence_count(tmp_path):
    np.save(tmp_path / "a.npy", _room())
    np.save(tmp_path / "far.npy", _room(500.0))
    line = refused("register", tmp_path / "a.npy", tmp_path / "far.npy")
    assert "0 correspondences" in line and "far.npy" in line
    code, out, _ = cli("register", tmp_path / "a.npy", tmp_path / "a.npy", "--json")
    assert code == 0 and json.loads(out)["correspondences"] >= 6


@pytest.mark.parametrize("command", ["register", "odometry"])
def test_a_named_params_file_that_is_missing_is_an_error(tmp_path, command):
    np.save(tmp_path / "a.npy", _room())
    np.save(tmp_path / "b.npy", _room(0.2))
    args = (tmp_path / "a.npy", tmp_path / "b.npy") if command == "register" else (tmp_path, "-o", tmp_path / "p.txt")
    assert "missing.yaml: no such parameter file" in refused(command, *args, "-p", tmp_path / "missing.yaml")


def test_odometry_out_an_existing_folder_is_refused(tmp_path):
    np.save(tmp_path / "a.npy", _room())
    np.save(tmp_path / "b.npy", _room(0.2))
    (tmp_path / "out").mkdir()
    assert f"--out {tmp_path / 'out'}: is a folder" in refused("odometry", tmp_path, "-o", tmp_path / "out")


def _tum(path: Path, stamps: list[float]) -> Path:
    path.write_text("".join(f"{t} {0.5 * i} {0.1 * i * i} 0 0 0 0 1\n" for i, t in enumerate(stamps)))
    return path


def test_tum_trajectories_are_associated_by_timestamp(tmp_path):
    stamps = [0.1 * i for i in range(10)]
    ref = _tum(tmp_path / "ref.txt", stamps)
    shifted = _tum(tmp_path / "shifted.txt", [t + 100 for t in stamps])
    assert "0 of 10 poses matched by timestamp within 0.01 s" in refused("traj-metrics", shifted, ref,
                                                                         "--format", "tum")
    # the estimate's poses 2..9 at the reference's stamps 2..9: paired by time, the error is zero; by line order
    # (the reference's first 8 poses) it would not be
    tail = tmp_path / "tail.txt"
    tail.write_text("".join(ref.read_text().splitlines(keepends=True)[2:]))
    code, out, err = cli("traj-metrics", tail, ref, "--format", "tum", "--align", "none")
    report = json.loads(out)
    assert code == 0 and report["poses"] == 8 and report["ate_rmse_m"] < 1e-9, err
    lines = ref.read_text().splitlines(keepends=True)
    swapped = tmp_path / "swapped.txt"
    swapped.write_text("".join([lines[1], lines[0], *lines[2:]]))
    assert "line 2: timestamp 0.000000 is not after line 1's 0.100000" in refused("traj-metrics", swapped, ref,
                                                                                  "--format", "tum")


def test_data_root_set_to_a_file_is_refused(tmp_path):
    (tmp_path / "root").write_text("not a folder")
    (tmp_path / "p.yaml").write_text(f"data:\n  root: {tmp_path / 'root'}\n")
    line = refused("prepare", "-p", tmp_path / "p.yaml", "--set", "ard16", "--stats-out", tmp_path / "s.json")
    assert f"data.root: {tmp_path / 'root'} is a file" in line


def test_a_gndnet_run_given_as_an_autoencoder_run_is_refused(tmp_path):
    from diffslam.experiments.ae.pipeline import load_autoencoder
    from diffslam.train import checkpoint

    checkpoint.save({"state_dict": {}, "meta": {"model": "gndnet", "variant": "baseline"}}, tmp_path / "model.pt")
    with pytest.raises(DataError, match="model.pt: not a range-image autoencoder run \\(a run of gndnet"):
        load_autoencoder(tmp_path, "cpu")


# --- names and outputs ------------------------------------------------------------------------------------------

def _notebook(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"cells": [{"cell_type": "code", "metadata": {"tags": ["parameters"]}, "outputs": [],
                                           "execution_count": None, "source": "x = 1\n"}],
                                "metadata": {}, "nbformat": 4, "nbformat_minor": 5}))
    return path


@pytest.mark.parametrize("name", ["../nb/x", "../../elsewhere/nb", "sub/x", "/abs/x", "..", ".hidden", "x/"])
def test_a_report_name_is_a_plain_name_of_the_notebooks_folder(tmp_path, name):
    """`report ../notebooks/dataset` overwrote the tracked notebook with its executed copy; `../../x` ran any
    notebook and wrote outside reports/."""
    source = _notebook(tmp_path / "nb" / "x.ipynb")
    before = source.read_bytes()
    line = refused("report", name, "--notebooks", tmp_path / "nb", "--out-dir", tmp_path / "reports")
    assert f"report name {name!r}: not a plain name of a notebook in {tmp_path / 'nb'}/" in line
    assert source.read_bytes() == before and not (tmp_path / "reports").exists()


def test_a_report_written_over_its_own_notebook_is_refused(tmp_path):
    source = _notebook(tmp_path / "nb" / "x.ipynb")
    before = source.read_bytes()
    line = refused("report", "x", "--notebooks", tmp_path / "nb", "--out-dir", tmp_path / "nb" / "." )
    assert "would overwrite its source" in line and source.read_bytes() == before


def _table(tmp_path: Path) -> tuple[Path, Path]:
    from diffslam.results.records import COLUMNS, RECORD_COLUMNS

    table, records = tmp_path / "t.csv", tmp_path / "r.csv"
    table.write_text(",".join(COLUMNS) + "\nt1,carla64,r,mse,slam,1.0,0.1,2,\nt1,carla64,r,mse,baseline,2.0,0.1,2,\n")
    records.write_text(",".join(RECORD_COLUMNS) + "\nt1,carla64,r,mse,slam,0,1.0\n")
    return table, records


@pytest.mark.parametrize("case", ["odometry-scan", "odometry-link", "odometry-params", "headline-table",
                                  "headline-records", "prepare-params"])
def test_an_output_that_is_an_input_is_refused_and_the_input_kept(tmp_path, case):
    """`odometry scans -o scans/000.bin` turned the scan into pose text; `headline --out t.csv` the table into JSON."""
    np.save(tmp_path / "000.npy", _room())
    np.save(tmp_path / "001.npy", _room(0.2))
    (tmp_path / "p.yaml").write_text("slam: {}\n")
    (tmp_path / "link.npy").symlink_to(tmp_path / "001.npy")
    table, records = _table(tmp_path)
    command, what = case.split("-")
    out = {"scan": tmp_path / "000.npy", "link": tmp_path / "link.npy", "params": tmp_path / "p.yaml",
           "table": table, "records": records}[what]
    args = {"odometry": ["odometry", tmp_path, "-o", out, "-p", tmp_path / "p.yaml"],
            "headline": ["headline", "--table", table, "--records", records, "--out", out],
            "prepare": ["prepare", "-p", tmp_path / "p.yaml", "--stats-out", out]}[command]
    before = {p: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    line = refused(*args)
    assert "is an input of this command" in line and str(out) in line
    assert {p: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


def test_a_written_output_that_the_command_read_is_refused_at_the_writer(tmp_path):
    """The writer's own guard, for commands without an up-front check: an input marked as read is not replaced."""
    from diffslam.atomic import atomic_write
    from diffslam.errors import ParamsError
    from diffslam.inputs import mark_input, reset

    table, _ = _table(tmp_path)
    before = table.read_bytes()
    mark_input(table)
    try:
        with pytest.raises(ParamsError, match="t.csv: is an input of this command"):
            atomic_write(tmp_path / "." / "t.csv", lambda tmp: tmp.write_text("{}"))
        assert table.read_bytes() == before
        atomic_write(table, lambda tmp: tmp.write_text("in place\n"), in_place=True)
        assert table.read_text() == "in place\n"
    finally:
        reset()
    atomic_write(table, lambda tmp: tmp.write_text("{}"))


def test_one_flipped_bit_in_a_saved_model_is_refused_on_load(tmp_path):
    """torch.load does not check its archive's CRCs: `evaluate` loaded the damaged weights and gave another MSE."""
    import zipfile

    from diffslam.train import checkpoint

    state = torch.nn.Linear(64, 64).state_dict()
    path = checkpoint.save({"state_dict": state, "meta": {"model": "x"}}, tmp_path / "model.pt")
    assert torch.equal(checkpoint.load_model_state(tmp_path)[0]["weight"], state["weight"])
    with zipfile.ZipFile(path) as archive:
        info = max(archive.infolist(), key=lambda i: i.file_size)
    raw = bytearray(path.read_bytes())
    at = info.header_offset  # a local header: 30 bytes, then the name and the extra field, then the data
    start = at + 30 + sum(int.from_bytes(raw[at + i:at + i + 2], "little") for i in (26, 28))
    raw[start + info.file_size // 2] ^= 0x04
    path.write_bytes(bytes(raw))
    with pytest.raises(DataError, match=rf"model.pt: damaged checkpoint: record '{info.filename}' does not match"):
        checkpoint.load_model_state(tmp_path)
    path.write_bytes(bytes(raw[:-200]))
    with pytest.raises(DataError, match="model.pt: not a readable checkpoint of diffslam"):
        checkpoint.load(path)


@pytest.mark.parametrize(("shape", "message"), [("point", "are all at one place"), ("line", "lie on one line")])
@pytest.mark.parametrize("command", ["register", "odometry"])
def test_registering_degenerate_scans_is_an_error(tmp_path, shape, message, command):
    """All points identical, or on a line: register exited 0 with the identity and a warning."""
    t = np.linspace(1, 10, 200, dtype=np.float32)[:, None]
    points = np.tile([[1.0, 2.0, 0.5]], (200, 1)).astype(np.float32) if shape == "point" else t * [1, 0.5, 0.1]
    np.save(tmp_path / "a.npy", _room())
    np.save(tmp_path / "b.npy", points.astype(np.float32))
    args = ([tmp_path / "b.npy", tmp_path / "a.npy"] if command == "register"
            else [tmp_path, "-o", tmp_path / "p.txt"])
    line = refused(command, *args)
    assert f"{tmp_path / 'b.npy'}: its 200 points {message}" in line
    assert not (tmp_path / "p.txt").exists()


def test_a_command_run_in_another_checkout_runs_that_checkout_s_code(tmp_path):
    """A queued DVC experiment runs in a copy of the repository at its commit; its stages' `diffslam` imported
    the workspace's edited `src/` (the editable install). Here a copy whose check-params says something else."""
    import os
    import shutil
    import subprocess

    root = Path(__file__).resolve().parents[1]
    copy = tmp_path / "exp"
    shutil.copytree(root / "src", copy / "src", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "params.yaml"):
        shutil.copy(root / name, copy / name)
    commands = copy / "src" / "diffslam" / "cli" / "report_commands.py"
    commands.write_text(commands.read_text().replace('typer.echo(f"{path}: ok")', 'typer.echo(f"{path}: queued ok")'))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DIFFSLAM_CHECKOUT_SRC")}
    script = [sys.executable, "-c", "from diffslam.cli import main; main()", "check-params"]
    ran = {where: subprocess.run(script, cwd=where, env=env, capture_output=True, text=True, timeout=120)
           for where in (copy, root)}
    assert ran[copy].stdout == "params.yaml: queued ok\n", ran[copy].stderr
    assert ran[root].stdout == "params.yaml: ok\n", ran[root].stderr
