"""The data formats register themselves (`diffslam.data.formats`): every module of the folder is found, an
unknown `data.<set>.source` is refused up front naming its key, and a new format needs no edit elsewhere."""

from __future__ import annotations

import pytest

from diffslam.config.data import DataParams
from diffslam.data import formats
from diffslam.data.formats import available_formats, importer_of, register_format
from diffslam.data.importers import import_sequence
from diffslam.data.prepare import prepare
from diffslam.errors import ParamsError


def test_every_module_of_the_folder_registers_its_format():
    from diffslam.data.formats.dslr import load_dslr_block
    from diffslam.data.formats.gndnet import import_gndnet_sequence
    from diffslam.data.formats.kitti import load_kitti_sequence

    assert available_formats() == {"dslr": load_dslr_block, "gndnet": import_gndnet_sequence,
                                   "kitti": load_kitti_sequence}


def test_a_registered_format_is_what_import_sequence_runs(monkeypatch, tmp_path):
    monkeypatch.setattr(formats, "_FORMATS", dict(formats._FORMATS))
    calls = []

    @register_format("toyformat")
    def load_toy(root, name, projection, grid, limit):
        calls.append((root, name, projection.width, limit))
        return "sequence"

    sp = DataParams().carla64.model_copy(update={"source": "toyformat", "path": str(tmp_path)})
    assert import_sequence(sp, "train", "00", None, "carla64") == "sequence"
    assert calls == [(tmp_path, "00", sp.sensor.width, sp.frames["train"] or None)]
    with pytest.raises(ParamsError, match="'toyformat' is already registered"):
        register_format("toyformat")(lambda *args: None)


def test_an_unknown_source_is_refused_before_anything_is_written(tmp_path):
    data = DataParams(root=str(tmp_path / "data"))
    data = data.model_copy(update={"ard16": data.ard16.model_copy(update={"source": "kiti", "path": str(tmp_path)})})
    with pytest.raises(ParamsError, match=r"data.ard16.source: unknown data source 'kiti' \(known: synthetic, dslr"):
        prepare(data)
    assert not (tmp_path / "data").exists()
    with pytest.raises(ParamsError, match="data.x.source"):
        importer_of("synthetic", "data.x.source")
