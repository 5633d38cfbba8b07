"""Ablations: the plan varies one factor at a time, overrides validate, results are written with the defaults."""

import pandas as pd
import pytest

from diffslam.errors import ParamsError
from diffslam.experiments.ablations.config import AblationFactor, AblationsParams
from diffslam.experiments.ablations.runner import get_key, plan, run_ablations, with_overrides
from diffslam.experiments.catalogue import Params
from diffslam.train.gamma import select_gamma


def _params(base_gamma: float | str = 1.0, **factors):
    ablations = AblationsParams(seeds=[0, 1], base={"gndnet.training.epochs": 3, "gndnet.training.warmup_epochs": 1,
                                                        "gndnet.training.slam_every": 1,
                                                        "gndnet.training.gamma": base_gamma}, factors=factors)
    return Params(ablations=ablations)


def test_overrides_set_dotted_keys_and_validate():
    params = with_overrides(Params(), {"slam.icp.gate": "accept", "gndnet.training.gamma": 0.5})
    assert params.slam.icp.gate == "accept" and get_key(params, "gndnet.training.gamma") == 0.5
    with pytest.raises(ParamsError, match="'slam.icp.gat' is not a params key"):
        with_overrides(Params(), {"slam.icp.gat": "accept"})
    with pytest.raises(ParamsError):
        with_overrides(Params(), {"slam.icp.gate": "sometimes"})


def test_plan_adds_the_reference_once_per_factor():
    params = _params(gate=AblationFactor(key="slam.icp.gate", values=["paper", "accept"]),
                     gamma=AblationFactor(key="gndnet.training.gamma", values=[0.1]))
    reference, runs = plan(params)
    assert reference.gndnet.training.epochs == 3
    assert [(f, s, d) for f, _, s, d, _ in runs] == [("gate", "paper", True), ("gate", "accept", False),
                                                     ("gamma", 1.0, True), ("gamma", 0.1, False)]


def test_plan_resolves_an_auto_reference_gamma_from_the_selection_file(tmp_path):
    metric = {0.001: 0.3, 0.01: 0.2, 1.0: 0.5}  # 0.001: the decade below the edge choice 0.01
    select_gamma([0.01, 1.0], metric.__getitem__, model="gndnet", out_path=tmp_path / "g.json")
    params = _params(base_gamma="auto", gamma=AblationFactor(key="gndnet.training.gamma", values=[1.0, 10.0]))
    reference, runs = plan(params, tmp_path / "g.json")
    assert reference.gndnet.training.gamma == 0.01  # the chosen gamma is the default row; the authors' 1 a row
    assert [(s, d) for _, _, s, d, _ in runs] == [(0.01, True), (1.0, False), (10.0, False)]
    assert plan(params)[0].gndnet.training.gamma == "auto"  # no file given: left for the runner to resolve


def test_run_ablations_trains_each_setting_once_per_seed(tmp_path):
    params = _params(gate=AblationFactor(key="slam.icp.gate", values=["accept"]),
                     gamma=AblationFactor(key="gndnet.training.gamma", values=[0.1, 10.0]))
    calls = []

    def runner(p, seed, out_dir):
        calls.append((p.slam.icp.gate, p.gndnet.training.gamma, seed, out_dir.name))
        return {"mse": p.gndnet.training.gamma + seed + (p.slam.icp.gate == "accept")}

    results = run_ablations(params, tmp_path / "ablations.csv", tmp_path / "models", runner=runner)
    assert len(calls) == 2 * 4  # reference, accept, 0.1, 10.0 for two seeds; the reference is shared
    back = pd.read_csv(tmp_path / "ablations.csv")
    assert len(back) == len(results) == 2 * 5
    ref = back[(back.factor == "gamma") & back.is_default]
    assert list(ref.value) == [1.0, 2.0] and set(back[back.factor == "gate"].setting) == {"paper", "accept"}
