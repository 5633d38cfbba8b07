"""params.yaml loading: the committed file validates, and bad keys give errors naming file and key."""

import pytest

from diffslam.config import load_params
from diffslam.errors import ParamsError


def test_committed_params_validate():
    load_params("params.yaml")


def test_unknown_top_level_key_is_named(tmp_path):
    bad = tmp_path / "p.yaml"
    bad.write_text("dataa: {}\n")
    with pytest.raises(ParamsError, match=r"p.yaml: dataa: unknown key \(did you mean 'data'\?\)"):
        load_params(bad)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ParamsError, match="no such parameter file"):
        load_params(tmp_path / "absent.yaml")
