"""The shared trainer: every model (GndNet, DSLR, AE_lidar) trains through `fit`.

Contract (stable; other models code against it):

    from diffslam.train import TrainTask, fit, seed_everything, resolve_device
    seed_everything(seed)                 # before building the model, so its initial weights follow the seed
    task = MyTask(...)                    # has .model, .batches(windows, generator), .losses(batch, slam)
    training = resolve_gamma(params.<model>.training, gamma_file("<model>"))   # `gamma: auto` -> chosen
    result = fit(task, training, out_dir, seed=seed, use_slam=variant == "slam",
                 resume=False, curves_path="metrics/curves/<model>/<run>.csv",
                 timings_path="metrics/timings/<model>/<run>.csv", meta={...},
                 validation=Validation(metric=lambda model: ..., higher_is_better=False))  # optional

- `TrainingParams` (`diffslam.config.training`): epochs, warmup_epochs, slam_every (k), gamma (or "auto"),
  gamma_grid, slam_gradient (sum|cap|balance), slam_grad_ratio, batch_size,
  optimiser (sgd|adam, lr, momentum, weight_decay, lr_step_epochs, lr_decay, grad_clip).
- Window epochs (`is_window_epoch`: epoch > warm-up and (epoch - warm-up) % k == 0, 1-based): in both
  variants `task.batches(True, generator)` yields windows of contiguous scans. The SLAM run's loss there is
  `losses["model"] + gamma * losses["slam"]` (`losses(batch, True)`; its gradient joined by
  `diffslam.train.slam_gradient`); the baseline, its matched control, takes `losses(batch, False)["model"]`
  on the same batches. Other epochs: `batches(False, ...)`, `losses["model"]`. Other keys are only logged.
- Checkpoint rule, one for both variants: with `validation` the best validation epoch's weights; without,
  the final epoch's, and the final epoch is then never a window epoch.
- gamma on validation: `select_gamma(grid, train_and_validate, model=...)` writes `metrics/gamma/<model>.json`.
- `out_dir/checkpoint.pt` after every epoch (atomic; `resume=True` continues, CPU-identical to an uninterrupted
  run), `out_dir/model.pt` at the end ({"state_dict", "meta"}; `load_model_state(out_dir)`).
- Curves CSV columns: see `diffslam.train.curves` (epoch, slam, lr, batches, skipped, loss_total,
  loss_model, loss_slam, loss_<other terms>).
- Device: `resolve_device(params.runtime)`; the task puts its model and batches there.
- Several processes (torchrun; `runtime.nproc > 1` launches it, `diffslam.train.launch`): every rank calls `fit`
  alike; each trains on whole task batches of its own (global batch = world size x batch), gradients averaged
  by DDP, rank 0 writes; see `diffslam.train.distributed`.
"""

import importlib

_HOMES = {
    "load_model_state": "checkpoint", "load_weights": "checkpoint", "resolve_device": "device",
    "GammaChoice": "gamma", "gamma_file": "gamma", "read_chosen_gamma": "gamma", "resolve_gamma": "gamma",
    "select_gamma": "gamma", "build_optimiser": "schedule", "is_slam_epoch": "schedule",
    "is_window_epoch": "schedule", "slam_epochs": "schedule", "derive_seed": "seeding",
    "seed_everything": "seeding", "FitResult": "trainer", "TrainTask": "trainer", "Validation": "trainer",
    "fit": "trainer", "train_epoch": "trainer",
}
"""Each name of the contract and the module that defines it. They load on first use (PEP 562): the processes
that only start others (`diffslam jobs`, the torchrun launcher: `diffslam.train.jobs`, `.launch`) then never
import torch, which costs 2-4 s of CPU a process (a training stage starts one such parent besides its jobs)."""

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    """The contract's name `name`, imported from its module on first use."""
    if name not in _HOMES:
        raise AttributeError(f"module 'diffslam.train' has no attribute {name!r}")
    return getattr(importlib.import_module(f"diffslam.train.{_HOMES[name]}"), name)
