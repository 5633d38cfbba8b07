"""prepare -> open_set -> Sequence: the on-disk format, its completeness rule, and the CLI's error handling."""

import json
import os
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from diffslam.data.benchmark import open_set, save_sequence
from diffslam.data.frame import LidarFrame
from diffslam.data.prepare import prepare
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.catalogue import load_params

TINY = {
    "carla64": {"splits": {"train": ["00"], "val": ["08"], "slam": ["0"]}, "frames": {"train": 2, "val": 1, "slam": 3},
                "sensor": {"beams": 16, "width": 64, "max_range": 40.0}},
    "ard16": {"splits": {"train": ["0"], "test": ["3"]}, "frames": {"train": 1, "test": 2},
              "sensor": {"beams": 16, "fov_up_deg": 15.0, "fov_down_deg": -15.0, "width": 64, "max_range": 40.0}},
    "kitti": {"splits": {"train": ["00"], "test": ["01"]}, "frames": {"train": 1, "test": 1},
              "sensor": {"beams": 16, "width": 64, "max_range": 40.0}},
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    params_file = root / "params.yaml"
    params_file.write_text(yaml.safe_dump({"data": {"root": str(root / "benchmark"), **TINY}}))
    data = load_params(params_file).data
    prepare(data, ("carla64", "ard16"))
    return data, params_file


def test_open_set_splits_and_sequences(tiny):
    data, _ = tiny
    bset = open_set(data.root, "carla64")
    assert bset.split("slam") == ["0"] and bset.split("train") == ["00"]
    assert bset.projection.height == 16 and bset.projection.width == 64
    assert bset.grid.shape == (100, 100)
    seq = bset.load("0")
    assert len(seq) == 3 and seq.dynamic.shape == (3, 16, 64, 5) and seq.static.dtype == np.float32
    assert seq.poses.dtype == np.float64 and seq.elevation.shape == (3, 100, 100)
    first = bset.load("0", max_frames=2)
    assert len(first) == 2 and np.array_equal(first.dynamic, seq.dynamic[:2])
    frame = seq.frame(1)
    assert isinstance(frame, LidarFrame) and frame.points.shape[1] == 4
    assert len(frame.points) == len(frame.labels) == int(seq.valid[1].sum())
    with pytest.raises(DataError, match="no split 'nope'"):
        bset.split("nope")
    with pytest.raises(DataError, match="no sequence"):
        bset.load("99")


def test_stored_scans_round_trip(tiny, tmp_path):
    data, _ = tiny
    seq = open_set(data.root, "ard16").load("3")
    again_file = save_sequence(tmp_path / "3.npz", seq)
    with np.load(again_file) as z:
        np.testing.assert_array_equal(z["dyn_range"], seq.dynamic[..., 3])
        np.testing.assert_array_equal(z["labels"], seq.labels)
    meta = json.loads((open_set(data.root, "ard16").path / "meta.json").read_text())
    assert meta["frames"] == {"0": 1, "3": 2} and meta["sensor"]["beams"] == 16


def test_incomplete_set_is_refused(tiny, tmp_path):
    data, _ = tiny
    with pytest.raises(DataError, match="build the set with `diffslam prepare`"):
        open_set(data.root, "kitti")  # never built
    src = open_set(data.root, "ard16").path
    broken = tmp_path / "ard16"
    broken.mkdir()
    (broken / "meta.json").write_text((src / "meta.json").read_text())
    (broken / "0.npz").write_bytes((src / "0.npz").read_bytes())
    with pytest.raises(DataError, match=r"incomplete set.*'3'"):
        open_set(tmp_path, "ard16")
    (broken / "3.npz").write_bytes(b"not a zip")
    with pytest.raises(DataError, match="cannot read sequence"):
        open_set(tmp_path, "ard16").load("3")


def test_a_killed_rebuild_keeps_the_previous_set(tiny, monkeypatch):
    """A prepare killed mid-set builds beside the old set: the old one still opens, unchanged, and no
    half-built folder is left."""
    data, _ = tiny
    import diffslam.data.prepare as prep

    set_dir = open_set(data.root, "ard16").path
    before = {p.name: p.read_bytes() for p in set_dir.iterdir()}

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(prep, "save_sequence", killed)
    with pytest.raises(KeyboardInterrupt):
        prep.prepare_set(data, "ard16")
    assert {p.name: p.read_bytes() for p in set_dir.iterdir()} == before
    assert not any(p.name.startswith(".") for p in set_dir.parent.iterdir())
    monkeypatch.undo()
    (set_dir / "stale.npz").write_bytes(b"left from another configuration")
    prep.prepare_set(data, "ard16")
    assert open_set(data.root, "ard16").split("test") == ["3"]
    assert not (set_dir / "stale.npz").exists()


def test_params_errors_name_the_key(tmp_path):
    bad = tmp_path / "p.yaml"
    bad.write_text(yaml.safe_dump({"data": {"carla64": {"sensr": {}}}}))
    with pytest.raises(ParamsError, match=r"data.carla64.sensr: unknown key \(did you mean 'sensor'\?\)"):
        load_params(bad)
    bad.write_text(yaml.safe_dump({"data": {"ard16": {"splits": {"test": ["3"]}, "frames": {}}}}))
    with pytest.raises(ParamsError, match="no frame count for split"):
        load_params(bad)
    bad.write_text(yaml.safe_dump({"data": {"kitti": {"source": "kitti", "splits": {"t": ["00"]},
                                                      "frames": {"t": 0}}}}))
    with pytest.raises(ParamsError, match="needs a path"):
        load_params(bad)
    bad.write_text(yaml.safe_dump({"data": {"kitti": {"splits": {"t": ["00"]}, "frames": {"t": 0}}}}))
    with pytest.raises(ParamsError, match="need a positive frame count"):
        load_params(bad)


def test_a_set_given_in_part_keeps_its_defaults(tmp_path):
    file = tmp_path / "p.yaml"
    file.write_text(yaml.safe_dump({"data": {"kitti": {"source": "kitti", "path": "/real/kitti"},
                                             "ard16": {"sensor": {"width": 2048}}}}))
    data = load_params(file).data
    assert data.kitti.source == "kitti" and data.kitti.splits["test"] == ["01", "05", "07", "09"]
    assert data.ard16.sensor.beams == 16 and data.ard16.sensor.width == 2048


def test_cli_reports_bad_input_in_one_line(tmp_path, monkeypatch, capsys):
    from diffslam.cli import main

    bad = tmp_path / "p.yaml"
    bad.write_text("data:\n  rooot: x\n")
    cases = [(["prepare", "--params", str(bad)], "p.yaml: data.rooot: unknown key (did you mean 'root'?)"),
             (["prepare", "--set", "carla46"], "--set: unknown set(s) ['carla46']"),
             (["dataset-stats", "--params", str(bad)], "data.rooot: unknown key")]
    for argv, expected in cases:
        monkeypatch.setattr(sys, "argv", ["diffslam", *argv])
        with pytest.raises(SystemExit) as exit_info:
            main()
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("diffslam: error: ") and err.count("\n") == 1
        assert expected in err


def _copy_set(tiny, tmp_path):
    src = open_set(tiny[0].root, "ard16").path
    (tmp_path / "ard16").mkdir()
    for file in src.iterdir():
        (tmp_path / "ard16" / file.name).write_bytes(file.read_bytes())
    return tmp_path / "ard16"


def test_a_truncated_npz_in_a_valid_set_is_a_data_error(tiny, tmp_path):
    set_dir = _copy_set(tiny, tmp_path)
    whole = (set_dir / "3.npz").read_bytes()
    for cut in (len(whole) // 2, len(whole) - 100, 200):
        (set_dir / "3.npz").write_bytes(whole[:cut])
        with pytest.raises(DataError, match=r"3.npz: cannot read sequence"):
            open_set(tmp_path, "ard16").load("3")
        with pytest.raises(DataError, match=r"3.npz: cannot read"):
            open_set(tmp_path, "ard16").load_poses("3")


@pytest.mark.parametrize(("key", "value", "message"), [
    ("dyn_range", np.nan, r"3.npz: 'dyn_range' holds NaN or inf"),
    ("sta_range", np.inf, r"3.npz: 'sta_range' holds NaN or inf"),
    ("poses", None, r"3.npz: 'poses' is \(2, 3, 4\)"),
    ("labels", "text", r"3.npz: 'labels' has dtype <U4"),
])
def test_bad_arrays_inside_an_npz_name_the_file_and_key(tiny, tmp_path, key, value, message):
    set_dir = _copy_set(tiny, tmp_path)
    with np.load(set_dir / "3.npz") as z:
        arrays = {k: z[k] for k in z.files}
    if key == "poses":
        arrays[key] = arrays[key][:, :3]
    elif value == "text":
        arrays[key] = np.full(arrays[key].shape, "text")
    else:
        arrays[key] = arrays[key].copy()
        arrays[key].flat[5] = value
    np.savez(set_dir / "3.npz", **arrays)
    with pytest.raises(DataError, match=message):
        open_set(tmp_path, "ard16").load("3")


def test_a_swap_killed_between_its_renames_is_undone_by_the_next_prepare(tiny, monkeypatch):
    data, _ = tiny
    import diffslam.data.prepare as prep

    set_dir = open_set(data.root, "ard16").path
    before = {p.name: p.read_bytes() for p in set_dir.iterdir()}
    renames = []

    def killed_after_first(src, dst):
        if renames:
            raise KeyboardInterrupt
        renames.append(src)
        os.replace(src, dst)

    monkeypatch.setattr(prep, "os", SimpleNamespace(replace=killed_after_first, path=os.path, chmod=os.chmod,
                                                    umask=os.umask))  # prepare's renames only
    with pytest.raises(KeyboardInterrupt):
        prep.prepare_set(data, "ard16")
    monkeypatch.undo()
    assert not set_dir.exists()  # the old set is aside, the new one not yet in place

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(prep, "save_sequence", killed)
    with pytest.raises(KeyboardInterrupt):
        prep.prepare_set(data, "ard16")  # fails too, but first puts the old set back
    assert {p.name: p.read_bytes() for p in set_dir.iterdir()} == before
