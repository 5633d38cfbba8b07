# smoke: the whole pipeline in about 4 minutes on a 2-core CPU (from an empty dvc.lock), to check that every stage runs and every
# table and report is written. One seed, a few frames, 2-3 epochs (the last one model-only): its numbers mean nothing.
# Apply with `diffslam profile apply smoke`, undo with `diffslam profile apply default`.
data:
  carla64:
    splits: {train: ['00', '01'], val: ['08'], test: ['09', '10'], slam: ['0']}
    frames: {train: 8, val: 4, test: 4, slam: 12}  # slam: the slam_branch stage's 12 scans
  ard16:
    splits: {train: ['0'], test: ['3']}
    frames: {train: 8, test: 12}
  kitti:
    splits: {train: ['00', '08'], test: ['01']}
    frames: {train: 12, test: 6}
gndnet:
  seeds: [0]
  val_sequences: ['08']  # the validation block of the smoke set's two training sequences
  training: {epochs: 3, warmup_epochs: 1, slam_every: 1, gamma_grid: [0.01, 1.0]}  # SLAM epoch 2, then model-only
dslr:
  datasets: [carla64, ard16]  # no KITTI stand-in: two stages fewer
  seeds: [0]
  max_train_frames: 32
  max_eval_frames: 4
  # enough steps that the decoder's output leaves Tanh's negative start (else the translations hold no points)
  autoencoder: {epochs: 2, batch_size: 4, optimiser: {lr: 0.005}}
  pair_discriminator: {epochs: 1}
  training: {epochs: 3, warmup_epochs: 1, slam_every: 1, batch_size: 4, gamma_grid: [0.01, 1.0]}
ae:
  seeds: [0]
  max_train_frames: 16
  max_eval_frames: 4
  training: {epochs: 3, warmup_epochs: 1, slam_every: 1, gamma_grid: [0.01, 1.0]}
navigation:
  runs: {carla64: ['0'], ard16: ['3']}
  max_frames: 12  # both odometries on every translation and reference: most of the stage's time
ablations:
  base: {gndnet.training.epochs: 3, gndnet.training.warmup_epochs: 1, gndnet.training.slam_every: 1}
  factors:
    gate: {key: slam.icp.gate, values: [paper, accept]}
