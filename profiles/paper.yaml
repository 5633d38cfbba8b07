# paper: the paper's sizes and schedules (Kumar et al., BMVC 2023; GndNet, DSLR and Caccia et al. for the
# models), for a GPU and the real datasets. Point the `data` sets at SemanticKITTI, CARLA-64 and ARD-16
# (`source`, `path`: see the README's "Real data") after applying it; the synthetic sets are scaled to the
# paper's sizes in case they are not. Expect days of GPU time (the paper: GndNet + SLAM about a day).
data:
  carla64:
    sensor: {width: 1024}
    frames: {train: 2048, val: 2048, test: 2048, slam: 2048}
  ard16:
    frames: {train: 2048, test: 2048}
  kitti:
    frames: {train: 1190, test: 1640}
gndnet:
  seeds: [0, 1, 2]
  frame_step: 2
  grid: {x_min: -50.0, x_max: 50.0, y_min: -50.0, y_max: 50.0, cell: 1.0, z_min: -6.0, z_max: 4.0}
  model: {pillar_channels: 64, widths: [128, 256]}
  training:
    epochs: 150
    warmup_epochs: 15
    slam_every: 5
    batch_size: 2
    optimiser: {name: sgd, lr: 0.01, momentum: 0.9, weight_decay: 0.0005, lr_step_epochs: 15, lr_decay: 0.8}
range_images:
  model: {base_channels: 64, latent: 160}  # DSLR's and AE_lidar's paper scale
dslr:
  model: {arch: paper}        # DSLR's own translator (the default is the masked inpainting one)
  seeds: [0, 1, 2]
  max_train_frames: 16384
  max_eval_frames: 1024
  training: {epochs: 50, warmup_epochs: 15, slam_every: 5}   # the adversarial stage, where the SLAM loss enters
ae:
  model: {arch: paper}        # Caccia's vector code (the default is the feature map)
  seeds: [0, 1, 2]
  max_train_frames: 16384
  max_eval_frames: 2048
  training: {epochs: 150, warmup_epochs: 50, slam_every: 10}  # k from the paper; warm-up from the authors' code
navigation:
  max_frames: 2048
ablations:
  seeds: [0, 1, 2]
