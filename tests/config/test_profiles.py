"""Profiles: every profile applies to params.yaml and validates; default restores the defaults; the CLI works."""

import shutil
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params, load_params
from diffslam.profiles import apply_profile, available_profiles, effective_overlay, leaf_keys, load_profile

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"


def _value(params: dict, key: str):
    for part in key.split("."):
        params = params[part]
    return params


def test_the_three_profiles_exist():
    assert {"smoke", "default", "paper"} <= set(available_profiles(PROFILES))


def test_default_resets_every_key_other_profiles_set_to_the_model_defaults():
    defaults = Params().model_dump(mode="json")
    reset = leaf_keys(effective_overlay("default", PROFILES))
    for name in ("smoke", "paper"):
        assert set(leaf_keys(load_profile(name, PROFILES))) <= set(reset), name
    for key, value in reset.items():
        assert value == _value(defaults, key), key


@pytest.mark.parametrize("name", ["smoke", "paper"])
def test_apply_then_default_round_trips(tmp_path, name):
    params = tmp_path / "params.yaml"
    shutil.copy(ROOT / "params.yaml", params)
    baseline = apply_profile("default", params, PROFILES)
    applied = apply_profile(name, params, PROFILES)
    for key, value in leaf_keys(load_profile(name, PROFILES)).items():
        assert _value(applied.model_dump(mode="json"), key) == yaml.safe_load(yaml.safe_dump(value)), key
    assert load_params(params) == applied
    assert "# Parameters of the whole pipeline" in params.read_text()  # comments kept
    assert apply_profile("default", params, PROFILES) == baseline == load_params(params)


def test_bad_profiles_are_named(tmp_path):
    with pytest.raises(ParamsError, match=r"absent.yaml: no such profile \(known: default, paper, smoke\)"):
        load_profile("absent", PROFILES)
    bad = tmp_path / "bad.yaml"
    bad.write_text("gndnet:\n  trainingg: {}\n")
    with pytest.raises(ParamsError, match="bad.yaml: gndnet.trainingg: unknown key"):
        load_profile(str(bad))
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("gndnet:\n  seeds: []\n")
    params = tmp_path / "params.yaml"
    shutil.copy(ROOT / "params.yaml", params)
    before = params.read_text()
    with pytest.raises(ParamsError, match="with profile"):
        apply_profile(str(wrong), params)
    assert params.read_text() == before  # nothing written when the result does not validate


def test_profile_cli(tmp_path):
    params = tmp_path / "params.yaml"
    shutil.copy(ROOT / "params.yaml", params)
    runner = CliRunner()
    listed = runner.invoke(app, ["profile", "list", "--profiles-dir", str(PROFILES)])
    assert listed.exit_code == 0 and "smoke" in listed.stdout
    shown = runner.invoke(app, ["profile", "show", "smoke", "--profiles-dir", str(PROFILES)])
    assert "gndnet.seeds = [0]" in shown.stdout
    applied = runner.invoke(app, ["profile", "apply", "smoke", "--params", str(params), "--profiles-dir",
                                  str(PROFILES)])
    assert applied.exit_code == 0 and load_params(params).gndnet.seeds == [0]
