# Parameters of the whole pipeline, one section per concern (DVC tracks each stage's section).
# Profiles: see README ("Profiles"). Every key is validated; an unknown key is an error.
runtime:                      # where training runs; nproc > 1: `diffslam train` re-executes under torchrun
  device: auto                # auto | cpu | cuda
  nproc: 1                    # processes on this machine (one per GPU); global batch = nproc x batch_size
  mixed_precision: false      # bfloat16 autocast on CUDA (SLAM loss stays float32)
  threads: null               # torch/OpenMP/MKL threads per process (null: 1 under cpu_isa avx2; the default if native)
  jobs: auto                  # training commands a stage runs at once: auto (all on CPU, cores shared; 1 on CUDA) | N
                              # (also caps a command's pieces side by side: gamma candidates, ablations, KISS-ICP)
  cpu_isa: avx2               # every library at AVX2 in every process: the same bits on every x86-64 CPU (README:
                              # "Same bits on every CPU"); native: the pin off, this CPU's own kernels (other bits)
data:
  root: data/benchmark
  seed: 0
  grid:
    x_min: -50.0
    x_max: 50.0
    y_min: -50.0
    y_max: 50.0
    cell: 1.0
  terrain:
    hills: 4
    hill_wavelength_m: [30.0, 120.0]
    max_slope: 0.12
    bumps: 4
    bump_wavelength_m: [6.0, 20.0]
    bump_amplitude_m: 0.05
  roadside:
    camber: 0.02
    curb_height_m: [0.1, 0.2]
    driveways_per_100m: 2.0
    ditch_depth_m: 0.5
    bank_height_m: 2.5
    bank_slope: 0.33
    bank_wavelength_m: [60.0, 200.0]
  scene:
    road_half_width: 7.0        # two 3.5 m lanes per direction (lanes_per_side)
    sidewalk_width: 3.0
    buildings_per_100m: 9.0
    building_gap_prob: 0.5
    poles_per_100m: 5.0
    trees_per_100m: 5.0
    parked_cars_per_100m: 3.0
    moving_cars_per_100m: 3.0
    pedestrians_per_100m: 6.0
    lead_car: true              # a vehicle ahead of and one behind the ego in its lane
    lanes_per_side: 2           # driving lanes per direction
    ego_lane: 0                 # the ego's lane of the right side, 0 the innermost
    platoon_vehicles: 4         # per same-direction lane beside the ego's: drive with it, the nearest 3-15 m away
    truck_share: 0.4            # of the moving vehicles: trucks and buses (7-12 m long, 3-3.8 m tall)
    parked_cars_dynamic: true   # movable, so dynamic (DSLR's convention): absent from the static scans
    open_stretch_share: 0.5     # open land: no buildings, walls or parked cars (trees, poles and bushes remain)
    open_tree_share: 1.0        # of the trees, kept on the open stretches
    bushes_per_100m: 30.0       # per side, on the open stretches
    lead_gap_m: [4.0, 12.0]     # bumper-to-bumper gap to the vehicles ahead and behind (a queue)
  ego:
    speed_range: [6.0, 12.0]
    turns_per_100m: 1.0
    max_turn_deg: 90.0
    min_turn_radius_m: 12.0
    max_lateral_accel: 3.0
    rate_hz: 10.0
  carla64:
    source: synthetic
    path: ""
    split_paths: {}
    scene: {}
    sensor:
      beams: 64
      fov_up_deg: 2.0
      fov_down_deg: -24.8
      width: 512
      max_range: 80.0
      min_range: 1.0
      height: 1.73
      range_noise_std: 0.02
      dropout: 0.02
    splits:                   # training: 16 blocks of 20 frames. Validation run 08, AE seeds 0/1: 8 x 40 7.41/7.57,
                              # 16 x 20 6.82/6.91, 32 x 10 9.36 (seed 0); DSLR seed 0: 11.21 -> 10.86
      train: ['00', '01', '02', '03', '04', '05', '06', '07', '15', '16', '17', '18', '19', '20', '21', '22']
      val: ['08']
      test: ['09', '10', '11', '12', '13', '14']
      slam: ['0', '1', '2', '3']
    frames:
      train: 20
      val: 40
      test: 40
      slam: 300
  ard16:
    source: synthetic
    path: ""
    split_paths: {}
    scene:                    # ARD-16 is an industrial site: a wider road, the ego in the middle lane with a
                              # platoon on either side, mostly trucks
      {lanes_per_side: 3, ego_lane: 1, road_half_width: 10.5, truck_share: 0.7}
    sensor:
      beams: 16
      fov_up_deg: 15.0
      fov_down_deg: -15.0
      width: 1024
      max_range: 100.0
      min_range: 1.0
      height: 1.73
      range_noise_std: 0.03
      dropout: 0.02
    splits:
      train: ['0', '1', '2']
      test: ['3']
    frames:
      train: 60
      test: 300
  kitti:
    source: synthetic
    path: ""
    split_paths: {}
    scene:                    # SemanticKITTI's stand-in: streets where odometry tracks, as on real KITTI (no platoon or
                              # queue driving with the ego; parked and oncoming cars remain). With them, the SLAM branch's
                              # odometry on the true scans missed the step length by 95-97 % on test runs 01-09
      {platoon_vehicles: 0, lead_car: false}
    sensor:
      beams: 64
      fov_up_deg: 2.0
      fov_down_deg: -24.8
      width: 512
      max_range: 80.0
      min_range: 1.0
      height: 1.73
      range_noise_std: 0.02
      dropout: 0.02
    splits:
      train: ['00', '02', '03', '04', '06', '08', '10']
      test: ['01', '05', '07', '09']
    frames:
      train: 40
      test: 40
slam:
  icp:
    solver: compiled            # compiled (Open3D, or for projective association the soft LM's kernel) | torch (the soft LM)
    refine_steps: 2             # open3d, weighted problems: weighted Gauss-Newton steps in torch after the library
    iterations: 10
    tolerance: 0.0              # > 0: stop once every pair's step is shorter (m + rad); 0: always `iterations` (the paper)
    max_distance: 1.0
    initial_damping: 1.0e-4
    lambda_min: 0.5
    lambda_max: 2.0
    D: 1.0
    sigma: 1.0
    gate: paper
    step_sharpness: 1.0
    nu: 200.0
    backward: implicit          # unroll (the paper: through every iteration) | implicit (one GN step at the solution)
    association: nearest       # organised scans: nearest (measured better on driving scans) | projective
    normal_neighbours: 20
    window: 1                   # >1: windowed projective search (k x k pixels) instead of the single pixel
    organised_normals: window   # organised scans: PCA over a pixel window (robust to range noise) | differences
    normal_window: 5
    pairs: sequential           # sequential (constant-velocity guess) | batched (all pairs of a batch at once)
  loss:
    mode: waypoint
    rotation_weight: 1.0
gndnet:
  dataset: kitti              # set under data.root: the synthetic SemanticKITTI stand-in by default
  seeds:
    - 0
    - 1
    - 2
  frame_step: 2               # train on every 2nd scan (the paper), so SLAM windows are contiguous
  val_sequences: ['10']       # held out of the train split (both variants): the validation block for gamma
  grid:                       # GndNet's own: [-50, 50) m, 1 m cells; z band of the input points
    x_min: -20.0
    x_max: 20.0
    y_min: -20.0
    y_max: 20.0
    cell: 1.0
    z_min: -6.0
    z_max: 4.0
  model:                      # GndNet's own: pillar_channels 64, widths [64, 128, 256]
    pillar_channels: 16
    widths:
      - 16
      - 32
  loss:
    smoothl1_weight: 0.9
    smoothness_weight: 0.1
    smoothl1_beta: 1.0
  selection:                  # non-ground weight of a point for the SLAM branch; tau is also the eval threshold
    mode: soft                # soft (differentiable) or hard (the paper's threshold, zero gradient)
    tau: 0.2
    temperature: 0.1
  slam:
    window: 4                 # contiguous (every frame_step-th) scans per SLAM window
    windows_per_batch: 1
    row_stride: 2             # the SLAM branch's range images: every 2nd beam, every 4th column
    col_stride: 4
    association: projective   # replaces slam.icp.association for GndNet's branch (on its strided range images)
    pixel_window: 3           # replaces slam.icp.window: a 3 x 3 pixel search (validation: as accurate as the KD-tree, faster)
    pairs: batched            # replaces slam.icp.pairs (validation: as accurate as sequential, one ICP call a step)
  training:                   # the paper: 150 epochs, warm-up 15, k 5; GndNet: SGD 0.01, StepLR(15, 0.8)
    epochs: 25                # 8 epochs (280 steps) left GndNet worse than a constant elevation
    warmup_epochs: 12         # 3 SLAM epochs (16, 20, 24), then one model-only epoch (no run ends on a SLAM epoch)
    slam_every: 4
    gamma: auto               # chosen on the validation block (metrics/gamma/gndnet.json); a number overrides
    gamma_grid: [0.0001, 0.001, 0.01, 1.0]   # tried by the gamma-selection stage when gamma is auto
    slam_gradient: sum        # sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance
    slam_grad_ratio: 1.0
    batch_size: 4
    optimiser:                # Adam: on 8 CPU epochs it fits far better than GndNet's SGD (MSE 0.11 vs 0.20 m^2)
      name: adam
      lr: 0.003
      momentum: 0.9
      weight_decay: 0.0005
      lr_step_epochs: 8       # halved every 8 epochs: 3e-3, 1.5e-3, 7.5e-4
      lr_decay: 0.5
      grad_clip: null
range_images:                 # shared by AE_lidar and DSLR (the same preprocessing and network sizes; AE_lidar's code: ae.model)
  preprocess:                 # Caccia: rows 5:45, every 2nd column -> 40 x 256; ARD-16: 16 x 512
    crop:
      carla64: {row_start: 5, row_stop: 45, column_step: 2}
      kitti: {row_start: 5, row_stop: 45, column_step: 2}
      ard16: {row_start: 0, row_stop: 16, column_step: 2}
    min_planar_radius_m: 2.65
    max_range_m: 80.0
    fill_holes: true
  model:                      # DSLR's own: base 64, latent 160; Caccia: base 64, latent 128-512
    {base_channels: 16, stages: 3, latent: 128,
     norm: batch, norm_groups: 8}   # validation (run 08), group against batch: Chamfer better (AE seeds 0/1 4.61/4.08
                                    # vs 4.95/5.01, DSLR 6.42 vs 7.41), SLAM-branch heading worse (AE 0.53 vs 0.36 deg,
                                    # DSLR 0.70 vs 0.48; the target is 0.5)
  reconstruction_loss: l1     # l1 (Caccia's, DSLR's) | l2. Validation (run 08, seed 0), Chamfer / SLAM branch's median
                              # step-length error on AE_lidar's outputs: l1 4.95 / 12.1 %, l2 3.56 / 89.8 %, l1 + 100 l2
                              # 3.65 / 52.3 %, berHu (quadratic beyond 0.05) 3.78 / 11.8 % (heading 0.52 deg); DSLR l2
                              # 6.56 vs 7.41. l2 meets 0.5 x mean_scan on runs 10 and 14 but its outputs lose the motion
  slam:                       # the SLAM branch: windows of contiguous scans; its own ICP association
    {window: 3, windows_per_batch: 8, slam_windows_per_batch: 1, max_windows_per_epoch: null, pixel_stride: 1,
     association: projective, pairs: batched}   # pairs: replaces slam.icp.pairs (validation: as accurate, fewer ICP calls)
  augment:                    # baseline batches, both variants: mirror (p 1/2) and a yaw of <= 8 of 256 columns
    mirror: true
    max_shift_columns: 8
dslr:
  datasets: [carla64, ard16]  # add kitti (trains on every sequence but 08, tests on 08, the paper): +4.6 min at 32 stage-1 epochs
  seeds: [0, 1, 2]
  max_train_frames: 256       # in all; the first frames of each training sequence (contiguous, for SLAM windows)
  max_eval_frames: 16         # first frames of each test run for the Chamfer distance
  adversarial_weight: 0.01    # weight of the adversarial BCE beside the L1 to the paired static scan
  model:                      # stage 3's translator: paper (DSLR's encoder -> frozen decoder) | inpaint (U-Net with
                              # a dynamic-mask head; output = input where static, filled where dynamic). Validation
                              # (run 08, seed 0; docs/dslr_translator.md): Chamfer / SLAM branch length error
    arch: inpaint             # paper 7.80 / 12.9 %, copy_input 0.86 on the old benchmark; new one: copy_input 21.2 / 94 %
    fill: chord               # new benchmark, learned mask: chord 7.98 / 9.1 %, nearest 4.48 / 23.1 % (arcs bias it)
    residual: false           # a learned residual on the fill: 4.37 / 27.0 % (nearest) - no gain in 9 epochs
    base_channels: 8          # the U-Net's; 16: 1.7 x the time a step
    mask_tolerance_m: 0.5
    mask_weight: 1.0          # 0.1: mask recall 0.18 on the old benchmark (1.0: 0.71; new benchmark 0.98, precision 0.92)
    mask_pos_weight: 2.0      # x the training pairs' static/dynamic pixel ratio (mask_balance): carla64 3.6, ard16 0.70;
    mask_balance: true        # validation run 08, seed 0: Chamfer 5.90 (a flat 4.0: 6.50, and ARD-16's mask all dynamic)
    inpaint_weight: 1.0
    validity_head: false
  removal:                    # the dynamic-removal references of Tables 2, A1, 3 (KISS-ICP's poses on the dynamic scans)
    dufomap: {resolution_m: 0.1, inflate_hits_m: 0.2, inflate_unknown: 1}   # DUFOMap's KITTI settings
    visibility: {neighbours: 3, margin_m: 0.5, margin_rel: 0.02, min_votes: 1}  # seen through by a neighbour frame
  discriminator: {hidden: 64, layers: 2}
  autoencoder:                # stage 1 (no SLAM loss, so no SLAM schedule): 3,072 Adam steps on carla64 (128 left a blur)
    epochs: 48                # 16 and 32 epochs: the L1 still fell 1.6 and 0.7 % an epoch at the end (curves/dslr/*/pretrain)
    batch_size: 8
    optimiser: {name: adam, lr: 0.002, momentum: 0.0, weight_decay: 0.0, lr_step_epochs: 16, lr_decay: 0.4,
                grad_clip: null}
  pair_discriminator:         # stage 2 (no SLAM loss): 2 epochs left it at chance (accuracy 0.51-0.59)
    epochs: 10
    batch_size: 8
    optimiser: {name: adam, lr: 0.001, momentum: 0.0, weight_decay: 0.0, lr_step_epochs: 1000, lr_decay: 1.0,
                grad_clip: null}
  training:                   # stage 3, adversarial; the paper: 50 epochs, warm-up 15, k 5 (7 SLAM epochs)
    epochs: 9                 # 3 SLAM epochs (4, 6, 8), then one model-only epoch (no run ends on a SLAM epoch)
    warmup_epochs: 2
    slam_every: 2
    gamma: auto               # chosen on CARLA-64's validation block (metrics/gamma/dslr.json); a number overrides
    gamma_grid: [0.0001, 0.001, 0.01, 1.0]   # tried by the gamma-selection stage when gamma is auto
    slam_gradient: sum        # sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance
    slam_grad_ratio: 1.0
    batch_size: 8
    optimiser: {name: adam, lr: 0.002, momentum: 0.0, weight_decay: 0.0, lr_step_epochs: 4, lr_decay: 0.5,
                grad_clip: null}   # lr 0.002: the inpainting translator's mask (old benchmark, 1e-3: Chamfer 5.85 vs 3.62)
ae:
  dataset: carla64
  scans: static               # the scans it reconstructs (and its SLAM loss compares with). Validation run 08, the SLAM
                              # branch's odometry on these targets: static 10.8 % / 0.12 deg, dynamic 90 % / 0.78 deg (the
                              # traffic moving with the ego): on the dynamic scans the SLAM loss would follow a wrong motion
  seeds: [0, 1, 2]
  max_train_frames: 320       # every frame of the 16 training blocks (20 each)
  max_eval_frames: 16
  model:                      # the code: feature_map (code_channels x 5 x 32) | paper (Caccia's range_images.model.latent
    arch: feature_map         # vector). Validation run 08, seed 0, SLAM branch on the reconstructions: the paper's vector
    code_channels: 8          # 84 % / 1.33 deg (Chamfer 6.22); feature maps of 4 / 8 / 16 / 32 channels 33 / 16-24 / 19 /
                              # 27 %, 0.79 / 0.58-0.88 / 0.85 / 0.76 deg, Chamfer 2.58 / 2.32-2.45 / 2.33 / 2.31 (docs/ae_code.md)
  training:                   # the paper: SLAM every 10th epoch; here 4 SLAM epochs (70, 73, 76, 79), then a model-only one
    epochs: 80                # ~3,200 Adam steps. Validation Chamfer (run 08), seeds 0/1, with range_images.augment:
    warmup_epochs: 67         # 62 epochs 5.59/6.58, 80 epochs 5.18/5.67 (without augmentation, 62 epochs 6.66/6.92;
                              # then 93 epochs and base_channels 32 did not help); latent 256 at 62 epochs: 5.70 (seed 0).
                              # Dense bottleneck + fused Adam: 80 epochs 4.95/5.01; 120 epochs (lr_step_epochs 30)
                              # 5.41/4.45; base_channels 32 at 80 epochs 5.87/5.55
    slam_every: 3
    gamma: auto               # chosen on the validation block (metrics/gamma/ae.json); a number overrides
    gamma_grid: [0.0001, 0.001, 0.01, 1.0]   # tried by the gamma-selection stage when gamma is auto
    slam_gradient: sum        # sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance
    slam_grad_ratio: 1.0
    batch_size: 8
    optimiser: {name: adam, lr: 0.002, momentum: 0.0, weight_decay: 0.0, lr_step_epochs: 20, lr_decay: 0.4,
                grad_clip: null}
navigation:                   # two odometries on DSLR's translations of each SLAM run (Table 3)
  runs:
    carla64: ['0', '1', '2', '3']
    ard16: ['3']
  max_frames: 80              # first frames of each run
  frame_icp:                  # the primary odometry: frame-to-frame point-to-plane ICP (Open3D), scan t onto t-1
    min_range_m: 2.0
    max_range_m: 80.0
    voxel_size_m: 0.5
    max_correspondence_m: 1.0
    normal_radius_m: 2.0
    normal_neighbours: 20
    max_iterations: 30
    constant_velocity: true
  kiss_icp:                   # the second odometry: KISS-ICP, a robust local-map odometry
    max_range_m: 80.0
    min_range_m: 2.0
    voxel_size_m: 1.0
    max_points_per_voxel: 20
    initial_threshold_m: 2.0
    min_motion_th_m: 0.1
  removal_poses: kiss_icp     # whose poses on the dynamic scans DUFOMap and the visibility check use
  rpe_delta: 1
  align: se3
ablations:                    # one factor at a time around the values above; the slam variant of `model`
  model: gndnet
  seeds: [0]
  base:                       # dotted key -> value set in every ablation run: a shorter schedule than the main runs
    gndnet.training.epochs: 4   # SLAM epoch 3, then a model-only epoch
    gndnet.training.warmup_epochs: 1
    gndnet.training.slam_every: 2
  factors:                    # key: the params key varied; values: the settings (the current value is added)
    gamma: {key: gndnet.training.gamma, values: [1.0, 10.0]}   # 1: the authors' weight
    k: {key: gndnet.training.slam_every, values: [1]}
    warmup: {key: gndnet.training.warmup_epochs, values: [0]}
    gate: {key: slam.icp.gate, values: [paper, accept]}
    backward: {key: slam.icp.backward, values: [unroll, implicit]}
    selection: {key: gndnet.selection.mode, values: [hard, soft]}
    loss_mode: {key: slam.loss.mode, values: [waypoint, relative_se2]}
