"""The matched control on a real task: AE_lidar's baseline and SLAM runs at gamma = 0 end bit-identical."""

from __future__ import annotations

import pytest
import torch
from helpers.range_data import make_set, small_params

from diffslam.experiments.ae.pipeline import build_task
from diffslam.experiments.catalogue import Params
from diffslam.train import fit, seed_everything


@pytest.mark.slow  # three 14-epoch training runs
@pytest.mark.parametrize("rule", ["sum", "cap"])
def test_autoencoder_baseline_is_the_slam_runs_matched_control(tmp_path, rule):
    """Warm-up 12 epochs (the SLAM term of a decoder this little trained has no gradient: its ICP stands still.
    Measured with the dense bottleneck and fused Adam: none after 4, 6, 8 and 10 warm-up epochs, a gradient
    after 12), one window epoch, a last epoch."""
    make_set(tmp_path / "data", "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09"], "slam": ["0"]})
    raw = small_params(tmp_path / "data")
    raw["ae"]["training"].update(epochs=14, warmup_epochs=12, slam_every=1)
    params = Params.model_validate(raw)

    def run(variant: str, gamma: float):
        training = params.ae.training.model_copy(update={"gamma": gamma, "slam_gradient": rule})
        seed_everything(0)
        task, _ = build_task(params.ae, params.range_images, params.slam, params.data.root, torch.device("cpu"))
        result = fit(task, training, tmp_path / f"{variant}{gamma}", seed=0, use_slam=variant == "slam")
        return task.model.state_dict(), result.curves

    (base, base_curves), (slam, slam_curves) = run("baseline", 0.0), run("slam", 0.0)
    assert slam_curves["loss_slam"].iloc[12] > 0 and base_curves["loss_slam"].isna().all()
    if rule == "cap":  # the SLAM term reaches the weights (under "sum": the gamma = 1e-3 run below differs)
        assert slam_curves["slam_grad_ratio"].iloc[12] > 0
    assert base_curves["windows"].tolist() == slam_curves["windows"].tolist() == [0] * 12 + [1, 0]
    assert base_curves["batches"].tolist() == slam_curves["batches"].tolist()
    assert all(torch.equal(base[k], slam[k]) for k in base)
    weighted, _ = run("slam", 1e-3)
    assert not all(torch.equal(base[k], weighted[k]) for k in base)
