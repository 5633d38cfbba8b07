# default: the default pipeline (about 25 minutes on a 2-core CPU, three seeds per variant). It names
# every key that another profile changes, with its default value, so `diffslam profile apply default`
# undoes `smoke` or `paper`. Keep it equal to the defaults of the params models (a test checks).
data:
  carla64:
    splits:
      train:
      - '00'
      - '01'
      - '02'
      - '03'
      - '04'
      - '05'
      - '06'
      - '07'
      val:
      - '08'
      test:
      - '09'
      - '10'
      - '11'
      - '12'
      - '13'
      - '14'
      slam:
      - '0'
      - '1'
      - '2'
      - '3'
    frames: {train: 40, val: 40, test: 40, slam: 300}
    sensor: {width: 512}
  ard16:
    splits:
      train:
      - '0'
      - '1'
      - '2'
      test:
      - '3'
    frames: {train: 60, test: 300}
  kitti:
    splits:
      train:
      - '00'
      - '02'
      - '03'
      - '04'
      - '06'
      - '08'
      - '10'
      test:
      - '01'
      - '05'
      - '07'
      - '09'
    frames: {train: 40, test: 40}
gndnet:
  seeds: [0, 1, 2]
  training:
    epochs: 8
    warmup_epochs: 2
    slam_every: 2
    batch_size: 4
    optimiser: {name: sgd, lr: 0.01, momentum: 0.9, weight_decay: 0.0005, lr_step_epochs: 4, lr_decay: 0.8}
  frame_step: 2
  grid: {x_min: -20.0, x_max: 20.0, y_min: -20.0, y_max: 20.0, cell: 1.0, z_min: -6.0, z_max: 4.0}
  model:
    pillar_channels: 16
    widths: [16, 32]
dslr:
  seeds: [0, 1, 2]
  max_train_frames: 128
  max_eval_frames: 64
  autoencoder: {epochs: 4, warmup_epochs: 4}
  pair_discriminator: {epochs: 2, warmup_epochs: 2}
  training: {epochs: 6, warmup_epochs: 2, slam_every: 2}
  model: {base_channels: 8, latent: 32}
ae:
  seeds: [0, 1, 2]
  max_train_frames: 256
  max_eval_frames: 64
  training: {epochs: 10, warmup_epochs: 4, slam_every: 3}
  model: {base_channels: 8, latent: 32}
navigation:
  runs:
    carla64:
    - '0'
    - '1'
    - '2'
    - '3'
    ard16:
    - '3'
  max_frames: 400
ablations:
  base: {gndnet.training.epochs: 4, gndnet.training.warmup_epochs: 1, gndnet.training.slam_every: 1}
  factors:
    gamma:
      key: gndnet.training.gamma
      values: [0.1, 10.0]
    k:
      key: gndnet.training.slam_every
      values: [2]
    warmup:
      key: gndnet.training.warmup_epochs
      values: [0]
    gate:
      key: slam.icp.gate
      values: [paper, accept]
    backward:
      key: slam.icp.backward
      values: [unroll, implicit]
    selection:
      key: gndnet.selection.mode
      values: [hard, soft]
    loss_mode:
      key: slam.loss.mode
      values: [waypoint, relative_se2]
  seeds: [0]
