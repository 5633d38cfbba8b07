"""What one SLAM epoch does to Adam's state and to the model-only steps after it, per SLAM-gradient mode.

    python benchmarks/studies/bench_slam_optimiser.py [--params params.yaml] [--gamma 1] [--warmup 4] [--after 3]

The AE_lidar task (`diffslam.experiments.ae.pipeline.build_task`) trains `--warmup` model-only epochs (Adam),
then, from that same state for every mode: one window epoch (the SLAM epoch at `--gamma`, or the matched
control's model-only window epoch for "control"), then `--after` model-only epochs. Printed per mode: the
median over the entries of Adam's second moment after the SLAM epoch / before it, |g_slam| / |g_model|
(mean over the epoch's batches; "cap"/"balance" only), L_slam / L_model (epoch means), and the training L1
(eval mode, all training frames) before, right after the SLAM epoch and after the model-only epochs.
Without `--params` it builds the tests' box-street benchmark (`tests/helpers/range_data.py`) in a temporary
folder, with a small autoencoder (base 8 channels, latent 16) and 16 SLAM windows of 3 scans.

Measured there (CPU, defaults, gamma 1): "sum" inflates the second moments 1.2e6 x (median) and the L1 after
the three model-only epochs is 0.121 against the control's 0.032; "cap" (ratio 1): 0.99 x and 0.033.
"""

from __future__ import annotations

import argparse
import copy
import sys
import tempfile
from pathlib import Path

import torch

from diffslam.config.training import TrainingParams
from diffslam.experiments.ae.pipeline import build_task
from diffslam.experiments.catalogue import Params, load_params
from diffslam.experiments.range_images.losses import reconstruction_loss
from diffslam.train import build_optimiser, seed_everything, train_epoch

MODES = ("control", "sum", "cap", "balance")


def fixture_params(root: Path, frames: int) -> Params:
    """Params of a tiny AE on the tests' box-street set (two training sequences of `frames` scans)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
    from helpers.range_data import make_set, small_params

    make_set(root, "carla64", {"train": ["00", "01"], "val": ["08"], "test": ["09"], "slam": ["0"]}, frames=frames)
    raw = small_params(root)
    raw["ae"].update(max_train_frames=2 * frames, model={"base_channels": 8, "stages": 3, "latent": 16},
                     slam={**raw["ae"]["slam"], "max_windows_per_epoch": None, "windows_per_batch": 1})
    return Params.model_validate(raw)


@torch.no_grad()
def training_l1(task) -> float:
    """Mean L1 of the model's reconstructions of all training frames (eval mode)."""
    task.model.eval()
    preds = torch.cat([task.forward(chunk) for chunk in task.inputs.split(32)])
    return float(reconstruction_loss(preds, task.targets))


def second_moments(optimiser: torch.optim.Optimizer) -> torch.Tensor:
    """All of Adam's exp_avg_sq entries, flattened."""
    return torch.cat([s["exp_avg_sq"].flatten() for s in optimiser.state.values()])


def run(params: Params, gamma: float, warmup: int, after: int, ratio: float) -> list[dict]:
    seed_everything(0)
    task, _ = build_task(params.ae, params.range_images, params.slam, params.data.root, torch.device("cpu"))
    training: TrainingParams = params.ae.training
    optimiser, _ = build_optimiser(task.model.parameters(), training.optimiser)
    for epoch in range(warmup):
        train_epoch(task, optimiser, training, False, seed_everything(100 + epoch))
    start_model, start_opt = copy.deepcopy(task.model.state_dict()), copy.deepcopy(optimiser.state_dict())
    l1_before = training_l1(task)
    rows = []
    for mode in MODES:
        task.model.load_state_dict(start_model)
        optimiser.load_state_dict(copy.deepcopy(start_opt))  # Adam would alias (and update) the saved tensors
        v_before = second_moments(optimiser).clone()
        config = training.model_copy(update={"gamma": gamma, "slam_gradient": "sum" if mode == "control" else mode,
                                             "slam_grad_ratio": ratio})
        stats = train_epoch(task, optimiser, config, mode != "control", seed_everything(200), windows=True)
        inflation = float((second_moments(optimiser) / v_before.clamp_min(1e-30)).median())
        l1_slam = training_l1(task)
        for epoch in range(after):
            train_epoch(task, optimiser, config, False, seed_everything(300 + epoch))
        rows.append({"mode": mode, "v_ratio": inflation, "grad_ratio": stats.get("slam_grad_ratio", float("nan")),
                     "l_slam_over_l_model": stats.get("loss_slam", float("nan")) / stats["loss_model"],
                     "l1_before": l1_before, "l1_after_slam": l1_slam, "l1_after": training_l1(task)})
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", type=Path, help="params.yaml with the AE's data (default: the tests' fixture)")
    parser.add_argument("--frames", type=int, default=24, help="scans per fixture sequence")
    parser.add_argument("--gamma", type=float, default=1.0)
    parser.add_argument("--ratio", type=float, default=1.0, help="slam_grad_ratio for cap / balance")
    parser.add_argument("--warmup", type=int, default=4, help="model-only epochs before the SLAM epoch")
    parser.add_argument("--after", type=int, default=3, help="model-only epochs after it")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        params = load_params(args.params) if args.params else fixture_params(Path(tmp), args.frames)
        rows = run(params, args.gamma, args.warmup, args.after, args.ratio)
    print(f"gamma {args.gamma}, ratio {args.ratio}, {args.warmup} warm-up epochs, {args.after} epochs after")
    print(f"{'mode':8} {'v after/before':>14} {'|g_s|/|g_m|':>11} {'L_s/L_m':>8} {'L1 before':>9} "
          f"{'L1 SLAM ep':>10} {'L1 after':>9}")
    for r in rows:
        print(f"{r['mode']:8} {r['v_ratio']:14.3g} {r['grad_ratio']:11.3g} {r['l_slam_over_l_model']:8.3g} "
              f"{r['l1_before']:9.4f} {r['l1_after_slam']:10.4f} {r['l1_after']:9.4f}")


if __name__ == "__main__":
    main()
