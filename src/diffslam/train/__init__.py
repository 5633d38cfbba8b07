"""The shared trainer: every model (GndNet, DSLR, AE_lidar) trains through `fit`.

Contract (stable; other models code against it):

    from diffslam.train import TrainTask, fit, seed_everything, resolve_device
    seed_everything(seed)                 # before building the model, so its initial weights follow the seed
    task = MyTask(...)                    # has .model, .batches(windows, generator), .losses(batch, slam)
    training = resolve_gamma(params.<model>.training, gamma_file("<model>"))   # `gamma: auto` -> chosen
    result = fit(task, training, out_dir, seed=seed, use_slam=variant == "slam",
                 resume=False, curves_path="metrics/curves/<model>/<run>.csv", meta={...},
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
- Curves CSV columns: see `diffslam.train.curves` (epoch, slam, lr, seconds, batches, skipped, loss_total,
  loss_model, loss_slam, loss_<other terms>).
- Device: `resolve_device(params.runtime)`; the task puts its model and batches there.
- Several processes (torchrun; `runtime.nproc > 1` launches it, `diffslam.train.launch`): every rank calls `fit`
  alike; each trains on whole task batches of its own (global batch = world size x batch), gradients averaged
  by DDP, rank 0 writes; see `diffslam.train.distributed`.
"""

from diffslam.train.checkpoint import load_model_state, load_weights
from diffslam.train.device import resolve_device
from diffslam.train.gamma import GammaChoice, gamma_file, read_chosen_gamma, resolve_gamma, select_gamma
from diffslam.train.schedule import build_optimiser, is_slam_epoch, is_window_epoch, slam_epochs
from diffslam.train.seeding import derive_seed, seed_everything
from diffslam.train.trainer import FitResult, TrainTask, Validation, fit, train_epoch

__all__ = ["FitResult", "GammaChoice", "TrainTask", "Validation", "build_optimiser", "derive_seed", "fit",
           "gamma_file", "is_slam_epoch", "is_window_epoch", "load_model_state", "load_weights", "read_chosen_gamma",
           "resolve_device", "resolve_gamma", "seed_everything", "select_gamma", "slam_epochs", "train_epoch"]
