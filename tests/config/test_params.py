"""params.yaml: the committed file validates and restates the code's defaults; bad keys give errors naming file
and key."""

import shutil
from pathlib import Path

import pytest
import yaml

from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params, load_params
from diffslam.profiles import apply_profile, leaf_keys

ROOT = Path(__file__).resolve().parents[2]


def test_committed_params_validate():
    load_params("params.yaml")


def test_unknown_top_level_key_is_named(tmp_path):
    bad = tmp_path / "p.yaml"
    bad.write_text("dataa: {}\n")
    with pytest.raises(ParamsError, match=r"p.yaml: dataa: unknown key \(did you mean 'data'\?\)"):
        load_params(bad)


def test_the_renamed_icp_backend_key_is_refused_with_its_new_name(tmp_path):
    """`slam.icp.backend` is now `solver`: a file still setting it gets one line naming file, key and the
    value to write instead."""
    old = tmp_path / "p.yaml"
    old.write_text("slam:\n  icp:\n    backend: open3d\n")
    with pytest.raises(ParamsError) as err:
        load_params(old)
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{old}: slam.icp: ")
    assert "'backend' is now 'solver': write 'solver: compiled'" in message


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ParamsError, match="no such parameter file"):
        load_params(tmp_path / "absent.yaml")


def test_params_yaml_restates_exactly_the_code_defaults(tmp_path):
    """One source of truth: the code's defaults. params.yaml (at the default profile) lists every key of
    `Params` with its default value, nothing more, so a new field needs its line in params.yaml."""
    params = tmp_path / "params.yaml"
    shutil.copy(ROOT / "params.yaml", params)
    apply_profile("default", params, ROOT / "profiles")
    listed = leaf_keys(yaml.safe_load(params.read_text()))
    defaults = leaf_keys(Params().model_dump(mode="json"))
    assert sorted(set(defaults) - set(listed)) == [], "keys missing from params.yaml"
    assert sorted(set(listed) - set(defaults)) == [], "keys of params.yaml the code does not define"
    differ = {k: (listed[k], defaults[k]) for k in defaults if yaml.safe_load(yaml.safe_dump(defaults[k])) != listed[k]}
    assert differ == {}, "params.yaml values that differ from the code's defaults"
