"""AE_lidar's code (`ae.model`): the feature-map autoencoder, the factory, the checkpoint's record of the code,
and the `pooled_code` reference sized to the code."""

from __future__ import annotations

import pytest
import torch
from helpers.range_data import make_set, small_params

from diffslam.errors import ParamsError
from diffslam.experiments.ae.config import AEModelParams
from diffslam.experiments.ae.model import build_autoencoder, code_values
from diffslam.experiments.ae.pipeline import load_autoencoder
from diffslam.experiments.ae.references import ae_reference_records
from diffslam.experiments.catalogue import Params
from diffslam.experiments.range_images.config import ModelParams
from diffslam.models.autoencoder import RangeAutoencoder
from diffslam.models.feature_map_autoencoder import FeatureMapAutoencoder
from diffslam.train import checkpoint

SIZES = ModelParams(base_channels=4, stages=2, latent=8)
MAP = AEModelParams(arch="feature_map", code_channels=3)


def test_the_feature_map_code_keeps_the_image_layout_and_the_output_its_range():
    torch.manual_seed(0)
    model = FeatureMapAutoencoder(16, 64, SIZES, code_channels=3).eval()
    images = torch.rand(2, 2, 16, 64) * 2 - 1
    codes = model.encode(images)
    assert codes.shape == (2, 3, 4, 16)
    out = model(images)
    assert out.shape == images.shape and out.abs().max() <= 1
    with pytest.raises(ParamsError, match="does not divide"):
        FeatureMapAutoencoder(18, 64, SIZES, code_channels=3)


def test_a_change_in_some_columns_moves_only_the_code_columns_that_see_them():
    """Each code cell sees a 10-pixel window of the image (two stride-2 convs of kernel 4), so changing columns
    0-3 leaves code columns 3 and on untouched: the code is a map of the scan, not a summary of it."""
    torch.manual_seed(0)
    model = FeatureMapAutoencoder(16, 64, SIZES, code_channels=3).eval()
    images = torch.rand(1, 2, 16, 64)
    changed = images.clone()
    changed[..., :4] = -images[..., :4]
    before, after = model.encode(images), model.encode(changed)
    assert not torch.allclose(before[..., :2], after[..., :2])
    torch.testing.assert_close(before[..., 3:], after[..., 3:])


def test_the_factory_builds_the_chosen_code_and_counts_its_values():
    for code, kind, values in ((AEModelParams(arch="paper"), RangeAutoencoder, 8), (MAP, FeatureMapAutoencoder, 192)):
        model = build_autoencoder(16, 64, SIZES, code).eval()
        assert isinstance(model, kind)
        assert code_values(16, 64, SIZES, code) == values == model.encode(torch.rand(1, 2, 16, 64)).numel()


def test_a_run_loads_with_its_own_code_and_a_run_without_one_is_the_papers(tmp_path):
    torch.manual_seed(0)
    images = torch.rand(2, 2, 16, 64)
    for name, code in (("map", MAP), ("paper", None)):
        model = build_autoencoder(16, 64, SIZES, code or AEModelParams(arch="paper")).eval()
        meta = {"height": 16, "width": 64, "scale_m": 10.0, "model": SIZES.model_dump()}
        if code is not None:
            meta["code"] = code.model_dump()
        checkpoint.save({"state_dict": model.state_dict(), "meta": meta}, tmp_path / name / "model.pt")
        loaded, _ = load_autoencoder(tmp_path / name, torch.device("cpu"))
        assert type(loaded) is type(model)
        with torch.no_grad():
            torch.testing.assert_close(loaded(images), model(images))


def test_pooled_code_is_pooled_to_the_size_of_the_models_code(tmp_path):
    """A larger code makes the trivial reference of its size sharper: its Chamfer distance falls."""
    make_set(tmp_path / "data", "carla64", {"train": ["00"], "val": ["08"], "test": ["09"], "slam": ["0"]})
    params = Params.model_validate(small_params(tmp_path / "data"))
    chamfer = {}
    for channels in (1, 8):
        ae = params.ae.model_copy(update={"model": MAP.model_copy(update={"code_channels": channels})})
        refs = ae_reference_records(ae, params.range_images, params.data.root)
        pooled = refs[(refs["variant"] == "pooled_code") & (refs["table"] == "table4")]
        chamfer[channels] = pooled["value"].item()
    assert chamfer[8] < chamfer[1]
