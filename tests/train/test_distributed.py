"""Data-parallel training: two gloo processes under torchrun match one process with the same global batch."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import torch

from diffslam.train import distributed, load_model_state
from diffslam.train.distributed import DistContext, RankBatchSampler
from diffslam.train.environment import TORCHRUN_ENV

sys.path.insert(0, str(Path(__file__).parent))
import distributed_worker as worker  # noqa: E402

WORKER = Path(__file__).parent / "distributed_worker.py"
COMPARED = ["epoch", "slam", "lr", "batches", "skipped", "loss_total", "loss_model", "loss_slam", "loss_mae"]


def test_sampler_deals_whole_batches_round_robin_and_pads():
    windows = [[0, 1, 2], [6, 7, 8], [3, 4, 5], [12, 13, 14], [9, 10, 11]]
    rank0 = RankBatchSampler(DistContext(0, 2, 0))(iter(windows))
    rank1 = RankBatchSampler(DistContext(1, 2, 0))(iter(windows))
    assert rank0 == [[0, 1, 2], [3, 4, 5], [9, 10, 11]]
    assert rank1 == [[6, 7, 8], [12, 13, 14], [0, 1, 2]]  # padded by cycling: same number of steps
    assert RankBatchSampler(DistContext(2, 3, 0))([[0, 1]]) == [[0, 1]]
    single = iter(windows)
    assert RankBatchSampler(DistContext())(single) is single  # one process: the task's own iterable


def test_single_process_helpers_are_the_identity(monkeypatch):
    for key in TORCHRUN_ENV:
        monkeypatch.delenv(key, raising=False)
    ctx = distributed.env_context()
    assert ctx == DistContext() and ctx.is_main and not ctx.active
    assert distributed.setup(torch.device("cpu")) == ctx
    assert distributed.mean_over_ranks({"loss_model": 1.5}, ctx) == {"loss_model": 1.5}
    assert distributed.all_finite(torch.tensor(2.0), ctx)
    assert not distributed.all_finite(torch.tensor(float("nan")), ctx)
    task = worker.PlaneTask(8)
    assert distributed.loss_function(task, ctx) == task.losses


def test_torchrun_environment_gives_rank_and_local_cuda_device(monkeypatch):
    monkeypatch.setenv("RANK", "5")
    monkeypatch.setenv("WORLD_SIZE", "8")
    monkeypatch.setenv("LOCAL_RANK", "1")
    ctx = distributed.env_context()
    assert (ctx.rank, ctx.world_size, ctx.local_rank, ctx.is_main, ctx.active) == (5, 8, 1, False, True)
    assert distributed.local_device(torch.device("cuda")) == torch.device("cuda", 1)
    assert distributed.local_device(torch.device("cpu")) == torch.device("cpu")


def _params(run_dir: Path) -> dict[str, torch.Tensor]:
    return load_model_state(run_dir)[0]


def _assert_same_run(got: Path, want: Path) -> None:
    pd.testing.assert_frame_equal(pd.read_csv(got / "curves.csv")[COMPARED],
                                  pd.read_csv(want / "curves.csv")[COMPARED], rtol=1e-4, atol=1e-6)
    a, b = _params(got), _params(want)
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=1e-4, atol=1e-5, msg=key)


@pytest.mark.slow
def test_two_gloo_processes_match_one_process_with_the_same_global_batch(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    for key in TORCHRUN_ENV:
        env.pop(key, None)
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2", str(WORKER),
           str(tmp_path / "dist"), "--batch-size", "8"]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-3000:]

    torch.set_num_threads(1)
    worker.run(tmp_path / "single", batch_size=16)  # one process, global batch 2 x 8
    single = pd.read_csv(tmp_path / "single" / "curves.csv")
    assert (single["skipped"] == 1).all() and (single["batches"] == 4).all()  # the poisoned batch, jointly
    assert single["slam"].tolist() == [0, 0, 1, 0, 0]  # the last epoch is model only
    _assert_same_run(tmp_path / "dist" / "straight", tmp_path / "single")

    killed = json.loads((tmp_path / "dist" / "killed.json").read_text())
    assert killed == {"model_pt": False, "curves_rows": 2}
    _assert_same_run(tmp_path / "dist" / "resumed", tmp_path / "single")
    # a rank-0-only writer: no temporary files of other ranks were left beside the outputs
    assert sorted(p.name for p in (tmp_path / "dist" / "straight").iterdir()) == \
        ["checkpoint.pt", "curves.csv", "model.pt"]


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_training_runs_on_cuda_with_mixed_precision(tmp_path):
    from diffslam.train import fit, seed_everything

    seed_everything(0)
    task = worker.PlaneTask(16)
    task.model.cuda()
    task.x, task.y = task.x.cuda(), task.y.cuda()
    result = fit(task, worker.training(), tmp_path / "run", seed=0, use_slam=True, mixed_precision=True)
    assert result.curves["loss_model"].iloc[-1] < result.curves["loss_model"].iloc[0]
    assert all(p.is_cuda for p in task.model.parameters())
