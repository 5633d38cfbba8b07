# Parameters of the whole pipeline, one section per concern (DVC tracks each stage's section).
# Written by `diffslam params defaults` from the params models (their defaults; each comment a field's
# description): change a default there, then rewrite this file. Profiles (`diffslam profile apply`, README
# "Profiles") set keys in place; every key is validated, an unknown key is an error. The measurements behind
# the defaults: docs/parameters.md.
runtime:                      # where training runs; nproc > 1: `diffslam train` re-executes under torchrun
  device: auto                # auto | cpu | cuda
  nproc: 1                    # processes on this machine (one per GPU); global batch = nproc x batch_size
  mixed_precision: false      # bfloat16 autocast on CUDA (SLAM loss stays float32)
  threads: null               # torch/OpenMP/MKL threads per process (null: 1 under cpu_isa avx2; the default if native)
  jobs: auto                  # commands a stage (or a command's pieces) runs at once: auto (all on CPU; 1 on CUDA) | N
  cpu_isa: avx2               # avx2: every library at AVX2, the same bits on every x86-64 CPU | native: the pin off (other bits)
data:                         # the benchmark: where it lives and how each set is made (the prepare stage)
  root: data/benchmark        # folder of the prepared sets
  seed: 0                     # seed of the simulated worlds (non-negative)
  grid:                       # GndNet's bird's-eye grid over x, y in the sensor frame (metres)
    x_min: -50.0              # rear edge, metres
    x_max: 50.0               # front edge, metres
    y_min: -50.0              # right edge, metres
    y_max: 50.0               # left edge, metres
    cell: 1.0                 # cell edge, metres
  terrain:                    # the height field: a few swells plus short bumps, all smooth sinusoids
    hills: 4                  # number of long sinusoids
    hill_wavelength_m: [30.0, 120.0] # range of the hills' wavelengths
    max_slope: 0.12           # bound on the summed hill slopes (rise over run)
    bumps: 4                  # number of short sinusoids
    bump_wavelength_m: [6.0, 20.0] # range of the bumps' wavelengths
    bump_amplitude_m: 0.05    # amplitude of each bump
  roadside:                   # the road's cross-section (`diffslam.data.sim.roadside`): camber, curbs, driveways, ditches and banks
    camber: 0.02              # cross fall of the lanes from the crown, rise over run
    curb_height_m: [0.1, 0.2] # range of the curbs' heights
    driveways_per_100m: 2.0   # per side: curb lowered to the road, with ramps
    ditch_depth_m: 0.5        # deepest ditch behind the sidewalk
    bank_height_m: 2.5        # highest cutting / deepest embankment beside the road
    bank_slope: 0.33          # rise over run of a bank
    bank_wavelength_m: [60.0, 200.0] # range of the banks' wavelengths along the road
  scene:                      # density of the static scene along the road and of the dynamic actors (per 100 m of road)
    road_half_width: 7.0      # metres, centreline to curb (7: two 3.5 m lanes per direction)
    sidewalk_width: 3.0       # metres, curb to building line
    buildings_per_100m: 9.0   # per side of the road
    building_gap_prob: 0.5    # share of building slots left open or walled
    poles_per_100m: 5.0       # per side
    trees_per_100m: 5.0       # per side
    parked_cars_per_100m: 3.0 # per side
    moving_cars_per_100m: 3.0 # per direction
    pedestrians_per_100m: 6.0 # on the sidewalks, both sides
    lead_car: true            # a vehicle ahead of and one behind the ego vehicle in its lane
    lanes_per_side: 2         # driving lanes per direction, each road_half_width / lanes_per_side wide
    ego_lane: 0               # the lane of the right side the ego drives, 0 the innermost
    platoon_vehicles: 4       # per same-direction lane beside the ego's: drive with it, the nearest 3-15 m away
    truck_share: 0.4          # of the moving vehicles: trucks and buses (7-12 m long, 3-3.8 m tall)
    parked_cars_dynamic: true # movable, so dynamic (DSLR's convention): absent from the static scans
    open_stretch_share: 0.5   # of the road, open land: no buildings, walls or parked cars (trees, poles, bushes remain)
    bushes_per_100m: 30.0     # per side, on the open stretches only
    open_tree_share: 1.0      # share of the trees kept on the open stretches
    lead_gap_m: [4.0, 12.0]   # bumper-to-bumper gap to the vehicles ahead and behind, metres (a queue)
  ego:                        # the ego vehicle's drive: speed varies smoothly, the road turns, the driver slows for bends
    speed_range: [6.0, 12.0]  # range of the ego's speed, m/s
    turns_per_100m: 1.0       # along the driven part of the road
    max_turn_deg: 90.0        # largest heading change of one turn, degrees
    min_turn_radius_m: 12.0   # tightest bend of the road's centreline
    max_lateral_accel: 3.0    # m/s^2; the ego slows for bends to stay within it
    rate_hz: 10.0             # sweeps per second; consecutive frames are consecutive sweeps
  carla64:                    # CARLA-64's stand-in: 64 beams; training in 16 blocks of 20 frames (more scenes, same frames)
    source: synthetic         # synthetic (the simulator) or a format of diffslam.data.formats (real data)
    path: ''                  # folder of the real data (not synthetic)
    split_paths: {}           # split -> its own folder, over `path`
    sensor:                   # A spinning LiDAR: `beams` rows equally spaced from `fov_up_deg` to `fov_down_deg`, `width` columns
      beams: 64               # rows of the range image, one per laser
      fov_up_deg: 2.0         # elevation of the top beam, degrees
      fov_down_deg: -24.8     # elevation of the bottom beam, degrees
      width: 512              # columns of the range image (azimuth steps of a sweep)
      max_range: 80.0         # farthest return, metres
      min_range: 1.0          # nearest return, metres
      height: 1.73            # mounting height above the ground under the vehicle, metres
      range_noise_std: 0.02   # Gaussian range noise, metres
      dropout: 0.02           # probability that a return is lost
    scene: {}                 # keys of `data.scene` this set's worlds change
    splits:                   # split -> its sequence names
      train: ['00', '01', '02', '03', '04', '05', '06', '07', '15', '16', '17', '18', '19', '20', '21', '22']
      val: ['08']
      test: ['09', '10', '11', '12', '13', '14']
      slam: ['0', '1', '2', '3']
    frames:                   # split -> frames per sequence (real data: at most; 0 = all)
      train: 20
      val: 40
      test: 40
      slam: 300
  ard16:                      # ARD-16's: an industrial site, a wider road, the ego in the middle lane, mostly trucks
    source: synthetic         # synthetic (the simulator) or a format of diffslam.data.formats (real data)
    path: ''                  # folder of the real data (not synthetic)
    split_paths: {}           # split -> its own folder, over `path`
    sensor:                   # A spinning LiDAR: `beams` rows equally spaced from `fov_up_deg` to `fov_down_deg`, `width` columns
      beams: 16               # rows of the range image, one per laser
      fov_up_deg: 15.0        # elevation of the top beam, degrees
      fov_down_deg: -15.0     # elevation of the bottom beam, degrees
      width: 1024             # columns of the range image (azimuth steps of a sweep)
      max_range: 100.0        # farthest return, metres
      min_range: 1.0          # nearest return, metres
      height: 1.73            # mounting height above the ground under the vehicle, metres
      range_noise_std: 0.03   # Gaussian range noise, metres
      dropout: 0.02           # probability that a return is lost
    scene:                    # keys of `data.scene` this set's worlds change
      lanes_per_side: 3
      ego_lane: 1
      road_half_width: 10.5
      truck_share: 0.7
    splits:                   # split -> its sequence names
      train: ['0', '1', '2']
      test: ['3']
    frames:                   # split -> frames per sequence (real data: at most; 0 = all)
      train: 60
      test: 300
  kitti:                      # SemanticKITTI's stand-in: streets where odometry tracks (no traffic driving with the ego)
    source: synthetic         # synthetic (the simulator) or a format of diffslam.data.formats (real data)
    path: ''                  # folder of the real data (not synthetic)
    split_paths: {}           # split -> its own folder, over `path`
    sensor:                   # A spinning LiDAR: `beams` rows equally spaced from `fov_up_deg` to `fov_down_deg`, `width` columns
      beams: 64               # rows of the range image, one per laser
      fov_up_deg: 2.0         # elevation of the top beam, degrees
      fov_down_deg: -24.8     # elevation of the bottom beam, degrees
      width: 512              # columns of the range image (azimuth steps of a sweep)
      max_range: 80.0         # farthest return, metres
      min_range: 1.0          # nearest return, metres
      height: 1.73            # mounting height above the ground under the vehicle, metres
      range_noise_std: 0.02   # Gaussian range noise, metres
      dropout: 0.02           # probability that a return is lost
    scene:                    # keys of `data.scene` this set's worlds change
      platoon_vehicles: 0
      lead_car: false
    splits:                   # split -> its sequence names
      train: ['00', '02', '03', '04', '06', '08', '10']
      test: ['01', '05', '07', '09']
    frames:                   # split -> frames per sequence (real data: at most; 0 = all)
      train: 40
      test: 40
slam:                         # the differentiable SLAM of the SLAM loss: its ICP and the loss itself
  icp:                        # Point-to-plane ICP: Open3D's iterations with the implicit gradient, or the soft Levenberg-Marquardt
    solver: compiled          # compiled (Open3D, or for projective association the soft LM's kernel) | torch (the soft LM)
    refine_steps: 2           # compiled solver, weighted problems: weighted Gauss-Newton steps in torch after the library
    iterations: 10            # LM iterations per scan pair (at most, with a tolerance)
    tolerance: 0.0            # > 0: stop once every pair's step is shorter (m + rad); 0: always `iterations` (the paper)
    max_distance: 1.0         # maximum correspondence distance, metres
    initial_damping: 0.0001   # LM damping at the first iteration (authors: 1e-4)
    lambda_min: 0.5           # damping factor when the look-ahead improves
    lambda_max: 2.0           # damping factor when the look-ahead worsens
    D: 1.0                    # eq. 4's D (gradSLAM fixes it to 1)
    sigma: 1.0                # sharpness of the damping gate, 1/m^2 (gradSLAM's B)
    gate: paper               # step gate: paper (eq. 5, gradSLAM) | accept (a soft form of LM's accept rule)
    step_sharpness: 1.0       # s of the step gate, 1/m^2 (gradSLAM's B2)
    nu: 200.0                 # gradSLAM's exponent of the 'paper' step gate
    backward: implicit        # unroll (the paper: through every iteration) | implicit (one GN step at the solution)
    association: nearest      # correspondences of organised scans: nearest (KD-tree) | projective (the pixel projected into)
    window: 1                 # k of the projective association's k x k pixel search (odd; 1: the single pixel)
    organised_normals: window # normals of organised scans: window (PCA over a pixel window) | differences
    normal_window: 5          # k of the k x k window of the 'window' normals (odd)
    normal_neighbours: 20     # k of the k-nearest-neighbour PCA normals (clouds)
    pairs: sequential         # sequential (one ICP call a step, constant-velocity guess) | batched (all pairs in one call)
  loss:                       # the SLAM loss between the trajectory of the model's scans and that of the target scans
    mode: waypoint            # waypoint (eq. 3: squared translation + rotation errors) | relative_se2 (authors' code: per-step MSE)
    rotation_weight: 1.0      # weight of the squared rotation error, m^2/rad^2
gndnet:                       # GndNet (ground elevation from pillars) and its SLAM branch
  dataset: kitti              # set under data.root (the synthetic SemanticKITTI stand-in)
  seeds: [0, 1, 2]            # one run per seed and variant
  frame_step: 2               # train on every n-th scan (the paper: 2), so SLAM windows are contiguous
  val_sequences: ['10']       # held out of the train split (both variants): the validation block for gamma
  grid:                       # the bird's-eye grid the model regresses (sensor frame) and the height band of its input points
    x_min: -20.0              # rear edge, metres
    x_max: 20.0               # front edge, metres
    y_min: -20.0              # right edge, metres
    y_max: 20.0               # left edge, metres
    cell: 1.0                 # cell edge, metres
    z_min: -6.0               # lowest input point kept, metres
    z_max: 4.0                # highest input point kept, metres
  model:                      # GndNet's own: pillar_channels 64, widths [64, 128, 256]
    pillar_channels: 16       # feature channels of a pillar
    widths: [16, 32]          # output channels of each encoder stage (the decoder mirrors them)
  loss:                       # L_model = smoothl1_weight * SmoothL1(elevation) + smoothness_weight * mean |second differences|
    smoothl1_weight: 0.9      # weight of the elevation's SmoothL1
    smoothness_weight: 0.1    # weight of the mean |second differences|
    smoothl1_beta: 1.0        # SmoothL1's beta, metres (quadratic below it)
  selection:                  # how the SLAM branch picks non-ground points from an elevation map
    mode: soft                # soft (differentiable) | hard (the paper's threshold, zero gradient)
    tau: 0.2                  # height above the ground of a non-ground point, metres (also the eval threshold)
    temperature: 0.1          # of the soft selection's sigmoid, metres
  slam:                       # windows of contiguous training scans for the SLAM loss, and the branch's ICP
    window: 4                 # contiguous (every frame_step-th) scans per SLAM window
    windows_per_batch: 1      # SLAM windows a batch
    row_stride: 2             # the branch's range images keep every n-th beam
    col_stride: 4             # the branch's range images keep every n-th column
    association: projective   # replaces slam.icp.association for the branch: projective (on its strided range images) | nearest
    pixel_window: 3           # replaces slam.icp.window: k of the projective k x k pixel search (odd)
    pairs: batched            # replaces slam.icp.pairs for the branch: batched (one ICP call a window) | sequential
  training:                   # the schedule (the paper: 150 epochs, warm-up 15, k 5)
    epochs: 25                # epochs in all (the last one model-only)
    warmup_epochs: 12         # epochs without the SLAM loss before the first SLAM epoch
    slam_every: 4             # k: after the warm-up, the SLAM loss on every k-th epoch
    gamma: auto               # the SLAM term's weight, or auto: the gamma-selection stage's choice (metrics/gamma/<model>.json)
    gamma_grid: [0.0001, 0.001, 0.01, 1.0] # tried by the gamma-selection stage when gamma is auto
    slam_gradient: sum        # sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance
    slam_grad_ratio: 1.0      # the ratio of cap and balance: |g_slam| / |g_model|
    batch_size: 4             # scans a batch (per process)
    optimiser:                # the optimiser and its step-decay learning-rate schedule
      name: adam              # sgd | adam
      lr: 0.003               # initial learning rate
      momentum: 0.9           # SGD's momentum
      weight_decay: 0.0005    # L2 weight decay
      lr_step_epochs: 8       # epochs between learning-rate steps
      lr_decay: 0.5           # factor of each learning-rate step
      grad_clip: null         # clip the gradient's norm to this (null: no clipping)
range_images:                 # what AE_lidar and DSLR share: preprocessing, autoencoder sizes, SLAM branch, augmentation
  preprocess:                 # Caccia's: rows 5:45, every 2nd column -> 40 x 256; ARD-16: 16 x 512
    crop:                     # crop per dataset name
      carla64:
        row_start: 5
        row_stop: 45
        column_step: 2
      kitti:
        row_start: 5
        row_stop: 45
        column_step: 2
      ard16:
        row_start: 0
        row_stop: 16
        column_step: 2
    min_planar_radius_m: 2.65 # drop returns nearer than this (Caccia: 7 m^2)
    max_range_m: 80.0         # clip planar distance and |z| to this before scaling
    fill_holes: true          # copy each row's nearest return into its pixels without one
  model:                      # DSLR's own: base 64, latent 160; Caccia: base 64, latent 128-512
    base_channels: 16         # channels of the first conv; doubled per stride-2 stage
    stages: 3                 # number of stride-2 conv stages (rows and columns must divide 2^stages)
    latent: 128               # size of the 1 x 1 latent code (Caccia: 128-512, DSLR: 160)
    norm: batch               # after the inner (transposed) convs: batch (BatchNorm: Caccia's, DCGAN's) | group (GroupNorm)
    norm_groups: 8            # GroupNorm's groups (the largest divisor of a layer's channels up to this)
  reconstruction_loss: l1     # the autoencoders' error on polar images: l1 (mean absolute: Caccia's, DSLR's) | l2 (mean squared)
  slam:                       # the SLAM branch: windows of contiguous scans, and its own ICP association
    window: 3                 # contiguous scans per SLAM window
    windows_per_batch: 8      # windows a batch
    slam_windows_per_batch: 1 # L_slam over this many of a batch's windows (a fresh random subset; null: all)
    max_windows_per_epoch: null # cap on the windows of a SLAM epoch (null: all, every frame as a baseline epoch)
    pixel_stride: 1           # the SLAM loss uses every n-th row and column of the range image
    association: projective   # replaces slam.icp.association for the branch: projective (on the range grid) | nearest
    pairs: batched            # replaces slam.icp.pairs for the branch: batched (one ICP call a batch) | sequential
  augment:                    # Training-time augmentation of baseline batches, both variants alike
    mirror: true              # mirror each frame left to right with probability 1/2
    max_shift_columns: 8      # turn each frame by a uniform circular shift of at most this many columns (0: none)
dslr:                         # DSLR's three training stages (autoencoder, pair discriminator, adversarial translator)
  datasets: [carla64, ard16]  # sets trained and tested; add kitti (tests on 08, the paper)
  seeds: [0, 1, 2]            # one run per seed and variant
  max_train_frames: 256       # frames in all, the first ones of each training sequence (contiguous)
  max_eval_frames: 16         # first frames of each test run for the Chamfer distance
  adversarial_weight: 0.01    # weight of the adversarial BCE beside the reconstruction loss to the static scan
  model:                      # stage 3's translator
    arch: inpaint             # paper (DSLR's encoder -> frozen decoder) | inpaint (U-Net with a dynamic-mask head)
    mask_tolerance_m: 0.5     # a pixel is dynamic (the mask's target) where the scans differ by more, metres, in d or z
    mask_weight: 1.0          # weight of the mask head's BCE
    mask_pos_weight: 2.0      # BCE weight of a dynamic pixel against a static one (x the static/dynamic ratio with mask_balance)
    mask_balance: true        # scale mask_pos_weight by the training pairs' static/dynamic pixel ratio
    inpaint_weight: 1.0       # weight of the inpainting head's reconstruction loss over the whole image
    base_channels: 8          # the U-Net's full-resolution channels, doubled per stage (null: range_images.model's)
    fill: chord               # the masked pixels' starting guess: chord between the row's static returns | nearest
    residual: false           # a learned residual on the row fill of the masked pixels (false: the network learns the mask)
    validity_head: false      # a ray-drop head: pixels it calls no-return leave the output's point cloud
  removal:                    # the dynamic-removal references of Tables 2, A1, 3 (KISS-ICP's poses on the dynamic scans)
    dufomap:                  # DUFOMap's KITTI settings
      resolution_m: 0.1       # voxel edge of its free/occupied map
      inflate_hits_m: 0.2     # d_s: distance around hits kept occupied
      inflate_unknown: 1      # d_p: voxels of unknown space inflated
    visibility:               # the range-image visibility check: a point is dynamic where neighbour frames see through it
      neighbours: 3           # frames on either side that vote
      margin_m: 0.5           # fixed part of the see-through margin, metres
      margin_rel: 0.02        # part of the margin proportional to the point's range
      min_votes: 1            # frames that must see through the point
  discriminator:              # the pair discriminator: an MLP on two concatenated latents
    hidden: 64                # width of each hidden layer
    layers: 2                 # hidden layers
  autoencoder:                # stage 1, the autoencoder on static and dynamic scans (no SLAM loss)
    epochs: 48                # epochs in all
    batch_size: 8             # scans a batch (per process)
    optimiser:                # the optimiser and its step-decay learning-rate schedule
      name: adam              # sgd | adam
      lr: 0.002               # initial learning rate
      momentum: 0.0           # SGD's momentum
      weight_decay: 0.0       # L2 weight decay
      lr_step_epochs: 16      # epochs between learning-rate steps
      lr_decay: 0.4           # factor of each learning-rate step
      grad_clip: null         # clip the gradient's norm to this (null: no clipping)
  pair_discriminator:         # stage 2, the pair discriminator on the latents (no SLAM loss)
    epochs: 10                # epochs in all
    batch_size: 8             # scans a batch (per process)
    optimiser:                # the optimiser and its step-decay learning-rate schedule
      name: adam              # sgd | adam
      lr: 0.001               # initial learning rate
      momentum: 0.0           # SGD's momentum
      weight_decay: 0.0       # L2 weight decay
      lr_step_epochs: 1000    # epochs between learning-rate steps
      lr_decay: 1.0           # factor of each learning-rate step
      grad_clip: null         # clip the gradient's norm to this (null: no clipping)
  training:                   # stage 3, adversarial, with the SLAM loss (the paper: 50 epochs, warm-up 15, k 5)
    epochs: 9                 # epochs in all (the last one model-only)
    warmup_epochs: 2          # epochs without the SLAM loss before the first SLAM epoch
    slam_every: 2             # k: after the warm-up, the SLAM loss on every k-th epoch
    gamma: auto               # the SLAM term's weight, or auto: the gamma-selection stage's choice (metrics/gamma/<model>.json)
    gamma_grid: [0.0001, 0.001, 0.01, 1.0] # tried by the gamma-selection stage when gamma is auto
    slam_gradient: sum        # sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance
    slam_grad_ratio: 1.0      # the ratio of cap and balance: |g_slam| / |g_model|
    batch_size: 8             # scans a batch (per process)
    optimiser:                # the optimiser and its step-decay learning-rate schedule
      name: adam              # sgd | adam
      lr: 0.002               # initial learning rate
      momentum: 0.0           # SGD's momentum
      weight_decay: 0.0       # L2 weight decay
      lr_step_epochs: 4       # epochs between learning-rate steps
      lr_decay: 0.5           # factor of each learning-rate step
      grad_clip: null         # clip the gradient's norm to this (null: no clipping)
navigation:                   # two odometries on DSLR's translations of each SLAM run (Table 3)
  runs:                       # SLAM runs per dataset
    carla64: ['0', '1', '2', '3']
    ard16: ['3']
  max_frames: 80              # frames of each run given to the odometries (the first ones)
  frame_icp:                  # the primary odometry: frame-to-frame point-to-plane ICP (Open3D), scan t onto t-1
    min_range_m: 2.0          # points nearer the sensor than this are dropped
    max_range_m: 80.0         # points farther than this are dropped
    voxel_size_m: 0.5         # voxel of the downsampling of both clouds
    max_correspondence_m: 1.0 # the gate: pairs farther apart are rejected
    normal_radius_m: 2.0      # the target normals' neighbourhood radius
    normal_neighbours: 20     # the target normals' most neighbours
    max_iterations: 30        # ICP iterations a pair
    constant_velocity: true   # start each pair from the previous step's motion
  kiss_icp:                   # the second odometry: KISS-ICP, a robust local-map odometry
    max_range_m: 80.0         # points farther than this are dropped
    min_range_m: 2.0          # points nearer than this are dropped
    voxel_size_m: 1.0         # KISS-ICP map voxel; its default is max_range / 100
    max_points_per_voxel: 20  # points a map voxel holds at most
    initial_threshold_m: 2.0  # the adaptive correspondence threshold's start
    min_motion_th_m: 0.1      # smallest motion that updates the adaptive threshold
  removal_poses: kiss_icp     # whose poses on the dynamic scans the removal references (DUFOMap, visibility) use
  rpe_delta: 1                # RPE pair spacing in frames
  align: se3                  # trajectory alignment before ATE
ae:                           # AE_lidar, the range-image autoencoder of Caccia et al., on the 64-beam set
  dataset: carla64            # set under data.root
  scans: static               # the scans it reconstructs (and its SLAM loss compares with)
  seeds: [0, 1, 2]            # one run per seed and variant
  max_train_frames: 320       # frames in all, the first ones of each training block
  max_eval_frames: 16         # first frames of each run for the Chamfer distance
  model:                      # AE_lidar's code: a feature map or Caccia's vector
    arch: feature_map         # the code: feature_map (code_channels x 5 x 32) | paper (Caccia's vector)
    code_channels: 8          # channels of the feature-map code (feature_map only)
  training:                   # 4 SLAM epochs (70, 73, 76, 79), then a model-only one (the paper: SLAM every 10th epoch)
    epochs: 80                # epochs in all (the last one model-only)
    warmup_epochs: 67         # epochs without the SLAM loss before the first SLAM epoch
    slam_every: 3             # k: after the warm-up, the SLAM loss on every k-th epoch
    gamma: auto               # the SLAM term's weight, or auto: the gamma-selection stage's choice (metrics/gamma/<model>.json)
    gamma_grid: [0.0001, 0.001, 0.01, 1.0] # tried by the gamma-selection stage when gamma is auto
    slam_gradient: sum        # sum (the paper; one backward) | cap (|gamma g_slam| <= ratio |g_model|) | balance
    slam_grad_ratio: 1.0      # the ratio of cap and balance: |g_slam| / |g_model|
    batch_size: 8             # scans a batch (per process)
    optimiser:                # the optimiser and its step-decay learning-rate schedule
      name: adam              # sgd | adam
      lr: 0.002               # initial learning rate
      momentum: 0.0           # SGD's momentum
      weight_decay: 0.0       # L2 weight decay
      lr_step_epochs: 20      # epochs between learning-rate steps
      lr_decay: 0.4           # factor of each learning-rate step
      grad_clip: null         # clip the gradient's norm to this (null: no clipping)
ablations:                    # one factor at a time around the values above; the slam variant of `model`
  model: gndnet               # the model whose slam variant is ablated
  seeds: [0]                  # one run per seed and setting
  base:                       # dotted key -> value set in every ablation run: a shorter schedule than the main runs
    gndnet.training.epochs: 4
    gndnet.training.warmup_epochs: 1
    gndnet.training.slam_every: 2
  factors:                    # name -> the params key varied and its settings (the current value is added)
    gamma:
      key: gndnet.training.gamma
      values: [1.0, 10.0]
    k:
      key: gndnet.training.slam_every
      values: [1]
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
