"""The SLAM loss's gradient with the two ICP backward modes, `unroll` (the paper's: through every soft-LM
iteration) and `implicit` (iterations without gradient, one differentiable Gauss-Newton step at the
solution), on a model's actual SLAM batches: do they agree, and what does each cost?

    OMP_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/studies/bench_slam_backward.py gndnet
        [--params params.yaml] [--run RUN] [--batches 8]

The model is the trained baseline of `--run` (a run folder: models/gndnet/baseline/seed0,
models/ae/carla64/baseline/seed0, or DSLR's stages 1-2 folder models/dslr/carla64/pretrain/seed0, the
weights stage 3 starts from); without `--run`, freshly initialised. For each of the first `--batches`
SLAM batches of an epoch (the task's own windows, the reference trajectories of each mode computed first,
as the training stage does) it prints, for the gradient of L_slam with respect to the model's parameters:
  cosine      cos(g_unroll, g_implicit) over all parameters (1: same direction)
  norm ratio  |g_implicit| / |g_unroll|
  L_slam      the loss of each mode (they differ by the implicit mode's last Gauss-Newton step)
and the seconds of each mode's L_slam forward + backward (the model's forward included, L_model not),
then the medians, and the ratio of the mean times implicit / unroll.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import torch

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import Params, load_params
from diffslam.train import TrainTask, load_model_state, resolve_device, seed_everything

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for bench_train
from bench_train import BUILDERS  # noqa: E402  (the same task builders as the epoch benchmark)


def with_backward(params: Params, backward: str) -> Params:
    """`params` with `slam.icp.backward` set to `backward`."""
    icp = params.slam.icp.model_copy(update={"backward": backward})
    return params.model_copy(update={"slam": params.slam.model_copy(update={"icp": icp})})


def build(model: str, params: Params, device: torch.device, run: Path | None) -> TrainTask:
    """The model's training task (`bench_train.BUILDERS`) with the trained weights of run folder `run`
    (see the module docstring; None: fresh weights). DSLR's stage 3 is built from its stages 1-2 folder."""
    if model == "dslr" and run is not None:
        from diffslam.experiments.dslr.pipeline import build_adversarial_task

        return build_adversarial_task(params.dslr, params.range_images, params.slam, params.data.root,
                                      params.dslr.datasets[0], device, run)[0]
    task, _ = BUILDERS[model](params, device)
    if run is not None:
        state, _ = load_model_state(run, device)
        task.model.load_state_dict(state)
    return task


def slam_gradient(task: TrainTask, batch) -> tuple[torch.Tensor, float, float]:
    """(flat gradient of L_slam over the model's parameters, L_slam, seconds of forward + backward)."""
    params = [p for p in task.model.parameters() if p.requires_grad]
    tic = time.perf_counter()
    loss = task.losses(batch, True)["slam"]
    grads = torch.autograd.grad(loss, params, allow_unused=True)
    seconds = time.perf_counter() - tic
    flat = torch.cat([(torch.zeros_like(p) if g is None else g).reshape(-1) for p, g in zip(params, grads,
                                                                                          strict=True)])
    return flat, float(loss.detach()), seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", choices=sorted(BUILDERS))
    parser.add_argument("--params", default=str(DEFAULT_PARAMS))
    parser.add_argument("--run", type=Path, default=None, help="trained run folder (see the module docstring)")
    parser.add_argument("--batches", type=int, default=8)
    args = parser.parse_args(argv)
    base = load_params(args.params)
    device = resolve_device(base.runtime)
    tasks = {}
    for mode in ("unroll", "implicit"):
        seed_everything(0)
        task = build(args.model, with_backward(base, mode), device, args.run)
        task.model.train()
        task.prepare_references(None)
        tasks[mode] = task
    batches = list(tasks["unroll"].batches(True, seed_everything(0)))[: args.batches]
    print(f"model {args.model}  weights {args.run or 'fresh'}  device {device}  torch threads "
          f"{torch.get_num_threads()}  SLAM batches {len(batches)}")
    print(f"{'batch':>5} {'cosine':>8} {'norm ratio':>10} {'L_slam unroll':>14} {'L_slam implicit':>16} "
          f"{'s unroll':>9} {'s implicit':>10}")
    rows = []
    for k, batch in enumerate(batches):
        g_u, l_u, s_u = slam_gradient(tasks["unroll"], batch)
        g_i, l_i, s_i = slam_gradient(tasks["implicit"], batch)
        cosine = float(torch.nn.functional.cosine_similarity(g_u, g_i, dim=0))
        ratio = float(g_i.norm() / g_u.norm().clamp_min(1e-30))
        rows.append((cosine, ratio, s_u, s_i))
        print(f"{k:5d} {cosine:8.4f} {ratio:10.4f} {l_u:14.6g} {l_i:16.6g} {s_u:9.3f} {s_i:10.3f}")
    cosines, ratios, s_u, s_i = (list(c) for c in zip(*rows, strict=True))
    print(f"median cosine {statistics.median(cosines):.4f} (min {min(cosines):.4f}), median norm ratio "
          f"{statistics.median(ratios):.4f}; mean seconds unroll {statistics.mean(s_u):.3f}, implicit "
          f"{statistics.mean(s_i):.3f}: implicit / unroll {statistics.mean(s_i) / statistics.mean(s_u):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
