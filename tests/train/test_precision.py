"""Mixed precision: bfloat16 autocast on CUDA only, the SLAM loss kept in float32."""

from __future__ import annotations

import logging

import pytest
import torch

from diffslam.train import precision


@precision.float32
def _matmul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return a @ b


def test_cpu_runs_in_float32_with_a_warning(caplog, monkeypatch):
    monkeypatch.setattr(precision, "_warned", set())
    with caplog.at_level(logging.WARNING, logger="diffslam.train.precision"):
        with precision.autocast(torch.device("cpu"), enabled=True):
            out = _matmul(torch.ones(2, 2), torch.ones(2, 2))
    assert out.dtype == torch.float32 and "CUDA only" in caplog.text
    with precision.autocast(torch.device("cpu"), enabled=False):
        assert torch.equal(_matmul(torch.eye(2), torch.full((2, 2), 3.0)), torch.full((2, 2), 3.0))


def test_the_process_default_follows_configure():
    try:
        precision.configure(True)
        assert precision.enabled_by_default()
    finally:
        precision.configure(False)
    assert not precision.enabled_by_default()


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_autocast_is_bfloat16_except_in_float32_functions():
    a = torch.randn(8, 8, device="cuda")
    with precision.autocast(a.device, enabled=True):
        assert (a @ a).dtype == torch.bfloat16
        assert _matmul(a.bfloat16(), a).dtype == torch.float32
