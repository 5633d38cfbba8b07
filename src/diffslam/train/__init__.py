"""The shared trainer: every model (GndNet, DSLR, AE_lidar) trains through `fit`.

Contract (stable; other models code against it):

    from diffslam.train import TrainTask, fit, seed_everything, resolve_device
    seed_everything(seed)                 # before building the model, so its initial weights follow the seed
    task = MyTask(...)                    # has .model, .batches(slam, generator), .losses(batch, slam)
    result = fit(task, params.<model>.training, out_dir, seed=seed, use_slam=variant == "slam",
                 resume=False, curves_path="metrics/curves/<model>/<run>.csv", meta={...})

- `TrainingParams` (`diffslam.config.training`): epochs, warmup_epochs, slam_every (k), gamma, batch_size,
  optimiser (sgd|adam, lr, momentum, weight_decay, lr_step_epochs, lr_decay, grad_clip).
- Loss of a batch: `losses["model"] + gamma * losses["slam"]` on SLAM epochs (`is_slam_epoch`: epoch > warm-up
  and (epoch - warm-up) % k == 0, 1-based), `losses["model"]` otherwise; other keys are only logged.
- On SLAM epochs `task.batches(True, generator)` must yield windows of contiguous scans.
- `out_dir/checkpoint.pt` after every epoch (atomic; `resume=True` continues, CPU-identical to an uninterrupted
  run), `out_dir/model.pt` at the end ({"state_dict", "meta"}; `load_model_state(out_dir)`).
- Curves CSV columns: see `diffslam.train.curves` (epoch, slam, lr, seconds, batches, skipped, loss_total,
  loss_model, loss_slam, loss_<other terms>).
- Device: `resolve_device(params.runtime)`; the task puts its model and batches there.
- Several processes (torchrun; `runtime.nproc > 1` launches it, `diffslam.train.launch`): every rank calls `fit`
  alike; each trains on whole task batches of its own (global batch = world size x batch), gradients averaged
  by DDP, rank 0 writes; see `diffslam.train.distributed`.
"""

from diffslam.train.checkpoint import load_model_state
from diffslam.train.device import resolve_device
from diffslam.train.schedule import build_optimiser, is_slam_epoch, slam_epochs
from diffslam.train.seeding import derive_seed, seed_everything
from diffslam.train.trainer import FitResult, TrainTask, fit, train_epoch

__all__ = ["FitResult", "TrainTask", "build_optimiser", "derive_seed", "fit", "is_slam_epoch",
           "load_model_state", "resolve_device", "seed_everything", "slam_epochs", "train_epoch"]
