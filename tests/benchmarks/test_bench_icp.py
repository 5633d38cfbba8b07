"""benchmarks/bench_icp.py's SLAM-window figures run end to end (they once passed a SlamParams where odometry
takes IcpParams): every task, association, solver and backward prints a row."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from helpers.scripts import load_script

from diffslam.config import DEFAULT_PARAMS


def _bench():
    return load_script("benchmarks/bench_icp.py")


@pytest.mark.slow
def test_slam_window_figures_print_a_row_per_task_variant_and_backward(capsys):
    _bench().slam_window_figures(Path(DEFAULT_PARAMS), iterations=1, repeats=1, device=torch.device("cpu"),
                                 memory_scales=())
    rows = [line for line in capsys.readouterr().out.splitlines()
            if line.startswith(("| gndnet", "| ae / dslr")) and "| 1 |" in line]
    assert len(rows) == 2 * (4 * 2 + 2)  # tasks x (torch variants x backward modes + the two compiled-solver rows)
    assert all(float(row.split("|")[6]) > 0 for row in rows)  # a forward time was measured
