"""params.yaml: the committed file is what `diffslam params defaults` writes from the models' defaults; bad keys
give errors naming file and key."""

from pathlib import Path

import pytest
import yaml
from pydantic import Field
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.config.base import Section
from diffslam.config.defaults import MAX_COMMENT, comment_of, is_current, render, section_type
from diffslam.errors import ParamsError
from diffslam.experiments.catalogue import Params, load_params
from diffslam.profiles import apply_profile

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


def _strict(a, b) -> bool:
    """Equal values of equal types, all the way down (1 and 1.0 differ: DVC would see a changed param)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_strict(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(map(_strict, a, b))
    return a == b


def test_params_yaml_is_what_the_defaults_command_writes():
    """One source of truth: the models' defaults. params.yaml is their rendering (`diffslam params defaults`);
    a changed default or description without the file rewritten fails here."""
    assert is_current(Params, ROOT / "params.yaml"), "params.yaml is stale: run `diffslam params defaults`"


def test_the_rendered_file_reads_back_to_exactly_the_defaults(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(render(Params))
    assert load_params(path) == Params()
    assert _strict(yaml.safe_load(path.read_text()), Params().model_dump(mode="json"))


def test_the_default_profile_leaves_the_rendered_file_byte_identical(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(render(Params))
    apply_profile("default", path, ROOT / "profiles")
    assert path.read_text() == render(Params)


def test_every_key_of_the_models_has_a_comment():
    def missing(model, where=""):
        for name, field in model.model_fields.items():
            if comment_of(field, where + name) is None:
                yield where + name
            if section_type(field) is not None:
                yield from missing(section_type(field), f"{where}{name}.")

    assert list(missing(Params)) == [], "keys without a description"


def test_a_long_description_is_refused():
    class Wordy(Section):
        value: int = Field(1, description="x" * (MAX_COMMENT + 1))

    with pytest.raises(ValueError, match="value: its comment has"):
        render(Wordy)


def test_params_defaults_cli(tmp_path):
    out = tmp_path / "params.yaml"
    runner = CliRunner()
    assert runner.invoke(app, ["params", "defaults", "--out", str(out)]).exit_code == 0
    assert out.read_text() == render(Params)
    assert runner.invoke(app, ["params", "defaults", "--out", str(out), "--check"]).exit_code == 0
    out.write_text(out.read_text().replace("seed: 0 ", "seed: 1 "))
    stale = runner.invoke(app, ["params", "defaults", "--out", str(out), "--check"])
    assert stale.exit_code != 0 and isinstance(stale.exception, ParamsError)
