"""The experiment registry: a toy experiment registered from outside the package gets its
`diffslam train|evaluate|table <name>` commands, with paths from the command line (README, "Adding a model")."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import pytest
import typer
from typer.testing import CliRunner

from diffslam.cli import app
from diffslam.cli.experiment_commands import attach
from diffslam.errors import ParamsError
from diffslam.experiments.common.options import RunOutOption, SeedOption, VariantOption
from diffslam.experiments.common.paths import check_variant, run_dir
from diffslam.experiments.common.registry import Experiment, get_experiment, register, registered


def _train(variant: VariantOption, seed: SeedOption, out: RunOutOption) -> None:
    """Toy training: writes the run's variant and seed."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "model.json").write_text(json.dumps({"variant": check_variant(variant), "seed": seed}))


def _table(runs: Annotated[Path, typer.Option()], out: Annotated[Path, typer.Option()]) -> None:
    """Toy table: the seeds of the runs found under `runs`, one line each."""
    seeds = [json.loads(p.read_text())["seed"] for p in sorted(runs.glob("*/seed*/model.json"))]
    out.write_text("\n".join(map(str, seeds)))


TOY = Experiment("toy", {"train": {"toy": _train}, "table": {"toy": _table}})


def test_a_registered_experiment_gets_its_commands(tmp_path):
    attach(register(TOY))
    assert get_experiment("toy") is TOY and TOY in registered()
    runner = CliRunner()
    for seed in (0, 1):
        result = runner.invoke(app, ["train", "toy", "--variant", "slam", "--seed", str(seed),
                                     "--out", str(run_dir(tmp_path / "runs", "slam", seed))])
        assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["table", "toy", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "t.txt")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "t.txt").read_text() == "0\n1"
    result = runner.invoke(app, ["train", "toy", "--variant", "slamm", "--seed", "0", "--out", str(tmp_path / "x")])
    assert isinstance(result.exception, ParamsError) and "slamm" in str(result.exception)


def test_the_built_in_experiments_are_registered():
    assert {"gndnet", "dslr", "ae"} <= {e.name for e in registered()}


def test_registry_errors_name_the_experiment():
    with pytest.raises(ParamsError, match="no experiment 'absent'"):
        get_experiment("absent")
    with pytest.raises(ParamsError, match="already registered"):
        register(Experiment("gndnet", {}))
    with pytest.raises(ParamsError, match="`diffslam train gndnet` is already registered by 'gndnet'"):
        register(Experiment("other", {"train": {"gndnet": _train}}))
    with pytest.raises(ParamsError, match="unknown command groups"):
        Experiment("bad", {"plot": {}})
