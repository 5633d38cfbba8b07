# The whole pipeline: `dvc repro` (or `make repro`) regenerates every table of the paper.
# Stage commands call the `diffslam` console command of the project's virtual environment
# (`make repro` puts .venv/bin first on PATH; run `. .venv/bin/activate` before calling dvc yourself).
# Conventions (tests/test_pipeline.py checks them):
# - every path a command reads or writes is spelled on its command line, once;
# - source deps are folders (the experiment's package, slam/, train/, ...) holding every module the command
#   imports, so that a code change cannot leave a stale output;
# - `params` lists the exact keys a stage reads (keys used in ${...} are tracked by DVC itself);
# - every per-epoch curve is declared as a plot; every report notebook runs through `diffslam report NAME`.
# - results files hold results only: each training epoch's wall time goes to metrics/timings/ (`--timings`; committed,
#   the one output allowed to differ between runs). The training stages write them beside their outs, undeclared: DVC
#   would record each one's md5 in dvc.lock, which would then change on every run; `diffslam verify` compares
#   everything else with the commit.
stages:
  # --- data ---
  prepare:
    cmd: diffslam prepare --params params.yaml --stats-out metrics/dataset.json
    deps:
      - src/diffslam/data
      - src/diffslam/config
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - src/diffslam/filelock.py
    params:
      - data
      - range_images.preprocess.crop
      - runtime.cpu_isa   # the level the data are made at (dvc.lock records it; threads do not change the data)
    outs:
      - ${data.root}
      - metrics/dataset.json:
          cache: false
  dataset_report:
    cmd: diffslam report dataset -p root=${data.root} -p stats_path=metrics/dataset.json
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/dataset.ipynb
      - src/diffslam/reports
      - src/diffslam/data
      - ${data.root}
      - metrics/dataset.json
    params:
      - range_images.preprocess.crop
    outs:
      - reports/dataset.ipynb:
          cache: false
      - reports/dataset.html:
          cache: false
  # --- GndNet: Table 1 ---
  # gamma chosen on the validation block (gndnet.val_sequences, held out of training for both variants):
  # one seed, the shared warm-up, then one SLAM and one model-only epoch per gamma of the grid
  gamma_gndnet:
    cmd: diffslam train gndnet-gamma --out metrics/gamma/gndnet.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - gndnet.dataset
      - gndnet.frame_step
      - gndnet.val_sequences
      - gndnet.grid
      - gndnet.model
      - gndnet.loss
      - gndnet.selection
      - gndnet.slam
      - gndnet.training
      - slam
      - runtime
    outs:  # grid, metric per gamma, choice and rule: read by the training stages, not a DVC metric
      - metrics/gamma/gndnet.json:
          cache: false
  train_gndnet:  # both variants of a seed at once, sharing the cores (runtime.jobs; diffslam.train.jobs)
    matrix:
      seed: ${gndnet.seeds}
    cmd: >-
      diffslam jobs
      "train gndnet --variant baseline --seed ${item.seed} --out models/gndnet/baseline/seed${item.seed}
      --curves metrics/curves/gndnet/baseline_seed${item.seed}.csv
      --timings metrics/timings/gndnet/baseline_seed${item.seed}.csv --gamma metrics/gamma/gndnet.json"
      "train gndnet --variant slam --seed ${item.seed} --out models/gndnet/slam/seed${item.seed}
      --curves metrics/curves/gndnet/slam_seed${item.seed}.csv
      --timings metrics/timings/gndnet/slam_seed${item.seed}.csv --gamma metrics/gamma/gndnet.json"
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - metrics/gamma/gndnet.json
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:  # every gndnet key but seeds, so that adding a seed trains only the new runs
      - gndnet.dataset
      - gndnet.frame_step
      - gndnet.val_sequences
      - gndnet.grid
      - gndnet.model
      - gndnet.loss
      - gndnet.selection
      - gndnet.slam
      - gndnet.training
      - slam
      - runtime
    outs:
      - models/gndnet/baseline/seed${item.seed}
      - models/gndnet/slam/seed${item.seed}
      - metrics/curves/gndnet/baseline_seed${item.seed}.csv:
          cache: false
      - metrics/curves/gndnet/slam_seed${item.seed}.csv:
          cache: false
  evaluate_gndnet:
    matrix:
      variant: [baseline, slam]
      seed: ${gndnet.seeds}
    cmd: >-
      diffslam evaluate gndnet --run models/gndnet/${item.variant}/seed${item.seed}
      --out metrics/gndnet/${item.variant}_seed${item.seed}.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/gndnet/${item.variant}/seed${item.seed}
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:  # the model's own gndnet and slam parameters travel in its run folder
      - gndnet.dataset
      - runtime
    outs:  # not a DVC metric: it holds strings (protocol, paths); metrics/headline/ holds the numbers
      - metrics/gndnet/${item.variant}_seed${item.seed}.json:
          cache: false
  gndnet_slam_gradient:
    cmd: diffslam evaluate gndnet-gradient --out metrics/gndnet_slam_gradient.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - gndnet.dataset
      - gndnet.frame_step
      - gndnet.val_sequences
      - gndnet.grid
      - gndnet.model
      - gndnet.loss
      - gndnet.selection
      - gndnet.slam
      - gndnet.training
      - slam
      - runtime
    outs:  # a diagnostic with per-window lists and paths, read by the reports, not a DVC metric
      - metrics/gndnet_slam_gradient.json:
          cache: false
  references_gndnet:  # Table 1's reference predictors: no trained model, so they re-run only with the data
    cmd: diffslam evaluate gndnet-references --out metrics/references/gndnet.csv
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - gndnet.dataset
      - gndnet.frame_step
      - gndnet.grid
      - gndnet.selection
    outs:
      - metrics/references/gndnet.csv:
          cache: false
  table1_gndnet:
    cmd: >-
      diffslam table gndnet --metrics-dir metrics/gndnet --out tables/table1_gndnet.csv
      --records metrics/records/table1_gndnet.csv --references metrics/references/gndnet.csv
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - metrics/gndnet
      - metrics/references/gndnet.csv
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - gndnet.seeds
    outs:
      - tables/table1_gndnet.csv:
          cache: false
      - metrics/records/table1_gndnet.csv:
          cache: false
  # --- AE_lidar: Tables 4, A2 ---
  # gamma chosen on the validation block (the set's val split, run 08): one seed, the shared warm-up, then
  # one SLAM and one model-only epoch per gamma of the grid
  gamma_ae:
    cmd: diffslam train ae-gamma --out metrics/gamma/ae.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}/${ae.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/ae
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/feature_map_autoencoder.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ae.dataset
      - ae.scans
      - ae.max_train_frames
      - ae.max_eval_frames
      - ae.training
      - ae.model
      - range_images
      - slam
      - runtime
    outs:  # grid, metric per gamma, choice and rule: read by the training stages, not a DVC metric
      - metrics/gamma/ae.json:
          cache: false
  train_ae:  # both variants of a seed and the paper's autoencoder (baseline) at once, sharing the cores (runtime.jobs)
    matrix:
      seed: ${ae.seeds}
    cmd: >-
      diffslam jobs
      "train ae --variant baseline --seed ${item.seed} --out models/ae/${ae.dataset}/baseline/seed${item.seed}
      --curves metrics/curves/ae/${ae.dataset}/baseline/seed${item.seed}.csv
      --timings metrics/timings/ae/${ae.dataset}/baseline/seed${item.seed}.csv --gamma metrics/gamma/ae.json"
      "train ae --variant slam --seed ${item.seed} --out models/ae/${ae.dataset}/slam/seed${item.seed}
      --curves metrics/curves/ae/${ae.dataset}/slam/seed${item.seed}.csv
      --timings metrics/timings/ae/${ae.dataset}/slam/seed${item.seed}.csv --gamma metrics/gamma/ae.json"
      "train ae --variant baseline --paper-arch --seed ${item.seed} --out models/ae/${ae.dataset}/paper/seed${item.seed}
      --curves metrics/curves/ae/${ae.dataset}/paper/seed${item.seed}.csv
      --timings metrics/timings/ae/${ae.dataset}/paper/seed${item.seed}.csv --gamma metrics/gamma/ae.json"
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - metrics/gamma/ae.json
      - ${data.root}/${ae.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/ae
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/feature_map_autoencoder.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ae.scans
      - ae.max_train_frames
      - ae.training
      - ae.model
      - range_images
      - slam
      - runtime
    outs:
      - models/ae/${ae.dataset}/baseline/seed${item.seed}
      - models/ae/${ae.dataset}/slam/seed${item.seed}
      - models/ae/${ae.dataset}/paper/seed${item.seed}
      - metrics/curves/ae/${ae.dataset}/baseline/seed${item.seed}.csv:
          cache: false
      - metrics/curves/ae/${ae.dataset}/slam/seed${item.seed}.csv:
          cache: false
      - metrics/curves/ae/${ae.dataset}/paper/seed${item.seed}.csv:
          cache: false
  references_ae:  # Tables 4 and A2's reference predictors (no trained model)
    cmd: diffslam evaluate ae-references --out metrics/references/ae.csv
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}/${ae.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/ae
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/feature_map_autoencoder.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ae.scans
      - ae.max_train_frames
      - ae.max_eval_frames
      - range_images.preprocess
      - range_images.model
      - ae.model
    outs:
      - metrics/references/ae.csv:
          cache: false
  evaluate_ae:
    cmd: >-
      diffslam evaluate ae --runs models/ae/${ae.dataset} --out metrics/ae/chamfer.json
      --tables tables --records metrics/records --references metrics/references/ae.csv
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/ae/${ae.dataset}
      - metrics/references/ae.csv
      - ${data.root}/${ae.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/ae
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/feature_map_autoencoder.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ae.scans
      - ae.seeds
      - ae.max_eval_frames
      - range_images.preprocess
      - runtime
    outs:
      - metrics/ae/chamfer.json:
          cache: false
      - tables/table4_ae_chamfer.csv:
          cache: false
      - tables/tableA2_ae_chamfer_runs.csv:
          cache: false
      - metrics/records/table4_ae_chamfer.csv:
          cache: false
      - metrics/records/tableA2_ae_chamfer_runs.csv:
          cache: false
  # --- DSLR: Tables 2, 3, A1 ---
  dslr_pretrain:  # every seed of a dataset at once, sharing the cores (runtime.jobs; --for reads dslr.seeds)
    matrix:
      dataset: ${dslr.datasets}
    cmd: >-
      diffslam jobs --for seed=dslr.seeds
      "train dslr-pretrain --dataset ${item.dataset} --seed {seed} --out models/dslr/${item.dataset}/pretrain/seed{seed}
      --curves metrics/curves/dslr/${item.dataset}/pretrain/seed{seed}.csv
      --timings metrics/timings/dslr/${item.dataset}/pretrain/seed{seed}.csv"
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:  # stages 1-2 have no SLAM loss: neither `slam` nor the SLAM branch
      - dslr.seeds
      - dslr.max_train_frames
      - dslr.discriminator
      - dslr.autoencoder
      - dslr.pair_discriminator
      - range_images.preprocess
      - range_images.model
      - range_images.reconstruction_loss
      - range_images.augment
      - runtime
    outs:  # one folder a dataset (a stage's outputs cannot come from a list either)
      - models/dslr/${item.dataset}/pretrain
      - metrics/curves/dslr/${item.dataset}/pretrain:
          cache: false
  # stage 3's gamma chosen on CARLA-64's validation block (run 08) from its seed-0 stages 1-2: the shared
  # warm-up, then one SLAM and one model-only epoch per gamma of the grid; one gamma for every DSLR set
  gamma_dslr:
    cmd: >-
      diffslam train dslr-gamma --pretrained models/dslr/carla64/pretrain/seed0 --out metrics/gamma/dslr.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/dslr/carla64/pretrain/seed0
      - ${data.root}/carla64
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - dslr.max_train_frames
      - dslr.max_eval_frames
      - dslr.adversarial_weight
      - dslr.model
      - dslr.training
      - range_images.preprocess
      - range_images.reconstruction_loss
      - range_images.slam
      - range_images.augment
      - slam
      - runtime
    outs:  # grid, metric per gamma, choice and rule: read by the training stages, not a DVC metric
      - metrics/gamma/dslr.json:
          cache: false
  train_dslr:  # both variants of a dataset's seed at once, and the paper's translator (baseline), sharing the cores
    matrix:
      dataset: ${dslr.datasets}
      seed: ${dslr.seeds}
    cmd: >-
      diffslam jobs
      "train dslr --dataset ${item.dataset} --variant baseline --seed ${item.seed}
      --pretrained models/dslr/${item.dataset}/pretrain/seed${item.seed}
      --out models/dslr/${item.dataset}/baseline/seed${item.seed}
      --curves metrics/curves/dslr/${item.dataset}/baseline/seed${item.seed}.csv
      --timings metrics/timings/dslr/${item.dataset}/baseline/seed${item.seed}.csv --gamma metrics/gamma/dslr.json"
      "train dslr --dataset ${item.dataset} --variant slam --seed ${item.seed}
      --pretrained models/dslr/${item.dataset}/pretrain/seed${item.seed}
      --out models/dslr/${item.dataset}/slam/seed${item.seed}
      --curves metrics/curves/dslr/${item.dataset}/slam/seed${item.seed}.csv
      --timings metrics/timings/dslr/${item.dataset}/slam/seed${item.seed}.csv --gamma metrics/gamma/dslr.json"
      "train dslr --dataset ${item.dataset} --variant baseline --paper-arch --seed ${item.seed}
      --pretrained models/dslr/${item.dataset}/pretrain/seed${item.seed}
      --out models/dslr/${item.dataset}/paper/seed${item.seed}
      --curves metrics/curves/dslr/${item.dataset}/paper/seed${item.seed}.csv
      --timings metrics/timings/dslr/${item.dataset}/paper/seed${item.seed}.csv --gamma metrics/gamma/dslr.json"
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - metrics/gamma/dslr.json
      - models/dslr/${item.dataset}/pretrain/seed${item.seed}
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:  # the model sizes come with the pretrained run folder
      - dslr.max_train_frames
      - dslr.adversarial_weight
      - dslr.model
      - dslr.training
      - range_images.preprocess
      - range_images.reconstruction_loss
      - range_images.slam
      - range_images.augment
      - slam
      - runtime
    outs:
      - models/dslr/${item.dataset}/baseline/seed${item.seed}
      - models/dslr/${item.dataset}/slam/seed${item.seed}
      - models/dslr/${item.dataset}/paper/seed${item.seed}
      - metrics/curves/dslr/${item.dataset}/baseline/seed${item.seed}.csv:
          cache: false
      - metrics/curves/dslr/${item.dataset}/slam/seed${item.seed}.csv:
          cache: false
      - metrics/curves/dslr/${item.dataset}/paper/seed${item.seed}.csv:
          cache: false
  references_dslr:  # Tables 2 and A1's reference predictors (no trained model)
    cmd: diffslam evaluate dslr-references --out metrics/references/dslr.csv
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - dslr.datasets
      - dslr.max_train_frames
      - dslr.max_eval_frames
      - dslr.removal
      - range_images.preprocess
      - navigation
    outs:
      - metrics/references/dslr.csv:
          cache: false
  evaluate_dslr:
    cmd: >-
      diffslam evaluate dslr --models models/dslr --out metrics/dslr/chamfer.json
      --tables tables --records metrics/records --references metrics/references/dslr.csv
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/dslr
      - metrics/references/dslr.csv
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - dslr.datasets
      - dslr.seeds
      - dslr.max_eval_frames
      - range_images.preprocess
      - runtime
    outs:
      - metrics/dslr/chamfer.json:
          cache: false
      - tables/table2_dslr_chamfer.csv:
          cache: false
      - tables/tableA1_dslr_chamfer_runs.csv:
          cache: false
      - metrics/records/table2_dslr_chamfer.csv:
          cache: false
      - metrics/records/tableA1_dslr_chamfer_runs.csv:
          cache: false
  navigate_dslr:
    cmd: >-
      diffslam evaluate navigation --models models/dslr --out metrics/navigation/odometry.json
      --trajectories metrics/trajectories --tables tables --records metrics/records
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/dslr
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - dslr.datasets
      - dslr.seeds
      - dslr.removal
      - range_images.preprocess
      - navigation
      - runtime
    outs:
      - metrics/trajectories:
          cache: false
      - metrics/navigation/odometry.json:
          cache: false
      - tables/table3_dslr_slam.csv:
          cache: false
      - metrics/records/table3_dslr_slam.csv:
          cache: false
  # --- ablations of the SLAM loss (on GndNet) ---
  ablations:
    cmd: >-
      diffslam ablate --params params.yaml --out metrics/ablations.csv --models models/ablations
      --gamma metrics/gamma/gndnet.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - metrics/gamma/gndnet.json
      - src/diffslam/experiments/ablations
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ablations
      - gndnet
      - slam
      - runtime
    outs:
      - models/ablations
      - metrics/ablations.csv:
          cache: false
  # --- figure samples (from trained models; the notebooks never train or run a model) ---
  figures_gndnet:
    cmd: >-
      diffslam figures gndnet --baseline models/gndnet/baseline/seed${gndnet.seeds[0]}
      --slam models/gndnet/slam/seed${gndnet.seeds[0]} --out reports/figures/gndnet_elevation.npz
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/gndnet/baseline/seed${gndnet.seeds[0]}
      - models/gndnet/slam/seed${gndnet.seeds[0]}
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/gndnet
      - src/diffslam/models/__init__.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - gndnet.dataset
      - runtime
    outs:
      - reports/figures/gndnet_elevation.npz:
          cache: false
  figures_dslr:
    cmd: >-
      diffslam figures dslr --dataset ${dslr.datasets[0]}
      --baseline models/dslr/${dslr.datasets[0]}/baseline/seed${dslr.seeds[0]}
      --slam models/dslr/${dslr.datasets[0]}/slam/seed${dslr.seeds[0]} --out reports/figures/dslr_range_images.npz
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/dslr/${dslr.datasets[0]}/baseline/seed${dslr.seeds[0]}
      - models/dslr/${dslr.datasets[0]}/slam/seed${dslr.seeds[0]}
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - dslr.model.mask_tolerance_m
      - range_images.preprocess
      - runtime
    outs:
      - reports/figures/dslr_range_images.npz:
          cache: false
  figures_ae:
    cmd: >-
      diffslam figures ae --baseline models/ae/${ae.dataset}/baseline/seed${ae.seeds[0]}
      --slam models/ae/${ae.dataset}/slam/seed${ae.seeds[0]} --out reports/figures/ae_range_images.npz
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/ae/${ae.dataset}/baseline/seed${ae.seeds[0]}
      - models/ae/${ae.dataset}/slam/seed${ae.seeds[0]}
      - ${data.root}/${ae.dataset}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/ae
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/feature_map_autoencoder.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ae.scans
      - dslr.model.mask_tolerance_m
      - range_images.preprocess
      - runtime
    outs:
      - reports/figures/ae_range_images.npz:
          cache: false
  # --- the SLAM-branch accuracy check: the branch's odometry on each baseline's outputs (shown in the Table 1, 2 and 4 reports) ---
  slam_branch:
    cmd: >-
      diffslam evaluate slam-branch --gndnet-run models/gndnet/baseline/seed${gndnet.seeds[0]}
      --dslr-run models/dslr/${dslr.datasets[0]}/baseline/seed${dslr.seeds[0]}
      --ae-run models/ae/${ae.dataset}/baseline/seed${ae.seeds[0]} --frames 12 --out metrics/slam_branch.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/workers.py
      - models/gndnet/baseline/seed${gndnet.seeds[0]}
      - models/dslr/${dslr.datasets[0]}/baseline/seed${dslr.seeds[0]}
      - models/ae/${ae.dataset}/baseline/seed${ae.seeds[0]}
      - ${data.root}
      - src/diffslam/experiments/__init__.py
      - src/diffslam/experiments/common
      - src/diffslam/experiments/slam_branch
      - src/diffslam/experiments/ae
      - src/diffslam/experiments/dslr
      - src/diffslam/experiments/gndnet
      - src/diffslam/experiments/range_images
      - src/diffslam/models/__init__.py
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/feature_map_autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/models/inpainting.py
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/config
      - src/diffslam/data
      - src/diffslam/metrics
      - src/diffslam/results
      - src/diffslam/slam
      - src/diffslam/train
    params:  # AE_lidar's and DSLR's branch ICP: slam, range_images.slam; GndNet's travels in its run folder
      - ae.scans
      - gndnet.dataset
      - range_images.preprocess
      - range_images.slam
      - slam
    outs:  # trajectories and per-step lists for the reports, not a DVC metric
      - metrics/slam_branch.json:
          cache: false
  # --- DVC's own views: one small numbers-only headline per table (`dvc metrics show`, `dvc exp show`) ---
  headline:
    matrix:
      table: [table1_gndnet, table2_dslr_chamfer, table3_dslr_slam, table4_ae_chamfer]
    cmd: >-
      diffslam headline --table tables/${item.table}.csv --records metrics/records/${item.table}.csv
      --out metrics/headline/${item.table}.json
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/config
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - tables/${item.table}.csv
      - metrics/records/${item.table}.csv
    metrics:
      - metrics/headline/${item.table}.json:
          cache: false
  trajectory_plots:
    cmd: diffslam trajectory-plots --trajectories metrics/trajectories --out metrics/plots/trajectories
    deps:
      - src/diffslam/cpu_pin.py
      - src/diffslam/reports
      - src/diffslam/results
      - metrics/trajectories
    outs:
      - metrics/plots/trajectories:
          cache: false
  # --- reports: each notebook executed by `diffslam report NAME` (papermill; every path a -p parameter) ---
  report_table1:
    cmd: >-
      diffslam report table1_gndnet -p table_path=tables/table1_gndnet.csv
      -p records_path=metrics/records/table1_gndnet.csv -p curves_dir=metrics/curves/gndnet
      -p seed=${gndnet.seeds[0]} -p elevation_path=reports/figures/gndnet_elevation.npz
      -p slam_branch_path=metrics/slam_branch.json
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/table1_gndnet.ipynb
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - tables/table1_gndnet.csv
      - metrics/records/table1_gndnet.csv
      - metrics/curves/gndnet
      - reports/figures/gndnet_elevation.npz
      - metrics/slam_branch.json
      - src/diffslam/experiments/slam_branch
    outs:
      - reports/table1_gndnet.ipynb:
          cache: false
      - reports/table1_gndnet.html:
          cache: false
  report_table2:
    cmd: >-
      diffslam report table2_dslr -p table2_path=tables/table2_dslr_chamfer.csv
      -p records2_path=metrics/records/table2_dslr_chamfer.csv -p tableA1_path=tables/tableA1_dslr_chamfer_runs.csv
      -p recordsA1_path=metrics/records/tableA1_dslr_chamfer_runs.csv -p curves_dir=metrics/curves/dslr
      -p seed=${dslr.seeds[0]} -p range_path=reports/figures/dslr_range_images.npz
      -p slam_branch_path=metrics/slam_branch.json
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/table2_dslr.ipynb
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - tables/table2_dslr_chamfer.csv
      - tables/tableA1_dslr_chamfer_runs.csv
      - metrics/records/table2_dslr_chamfer.csv
      - metrics/records/tableA1_dslr_chamfer_runs.csv
      - metrics/curves/dslr
      - reports/figures/dslr_range_images.npz
      - metrics/slam_branch.json
      - src/diffslam/experiments/slam_branch
    outs:
      - reports/table2_dslr.ipynb:
          cache: false
      - reports/table2_dslr.html:
          cache: false
  report_table3:
    cmd: >-
      diffslam report table3_navigation -p table_path=tables/table3_dslr_slam.csv
      -p records_path=metrics/records/table3_dslr_slam.csv -p trajectories_dir=metrics/trajectories
      -p seed=${dslr.seeds[0]}
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/table3_navigation.ipynb
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - tables/table3_dslr_slam.csv
      - metrics/records/table3_dslr_slam.csv
      - metrics/trajectories
    outs:
      - reports/table3_navigation.ipynb:
          cache: false
      - reports/table3_navigation.html:
          cache: false
  report_table4:
    cmd: >-
      diffslam report table4_ae -p table4_path=tables/table4_ae_chamfer.csv
      -p records4_path=metrics/records/table4_ae_chamfer.csv -p tableA2_path=tables/tableA2_ae_chamfer_runs.csv
      -p recordsA2_path=metrics/records/tableA2_ae_chamfer_runs.csv -p curves_dir=metrics/curves/ae
      -p seed=${ae.seeds[0]} -p range_path=reports/figures/ae_range_images.npz
      -p slam_branch_path=metrics/slam_branch.json
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/table4_ae.ipynb
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - tables/table4_ae_chamfer.csv
      - tables/tableA2_ae_chamfer_runs.csv
      - metrics/records/table4_ae_chamfer.csv
      - metrics/records/tableA2_ae_chamfer_runs.csv
      - metrics/curves/ae
      - reports/figures/ae_range_images.npz
      - metrics/slam_branch.json
      - src/diffslam/experiments/slam_branch
    outs:
      - reports/table4_ae.ipynb:
          cache: false
      - reports/table4_ae.html:
          cache: false
  report_overview:
    cmd: >-
      diffslam report overview -p tables_dir=tables -p records_dir=metrics/records
      -p trajectories_dir=metrics/trajectories -p stats_path=metrics/dataset.json
      -p slam_branch_path=metrics/slam_branch.json
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/overview.ipynb
      - metrics/dataset.json
      - metrics/slam_branch.json
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - metrics/trajectories
      - tables/table1_gndnet.csv
      - tables/table2_dslr_chamfer.csv
      - tables/tableA1_dslr_chamfer_runs.csv
      - tables/table3_dslr_slam.csv
      - tables/table4_ae_chamfer.csv
      - tables/tableA2_ae_chamfer_runs.csv
      - metrics/records/table1_gndnet.csv
      - metrics/records/table2_dslr_chamfer.csv
      - metrics/records/tableA1_dslr_chamfer_runs.csv
      - metrics/records/table3_dslr_slam.csv
      - metrics/records/table4_ae_chamfer.csv
      - metrics/records/tableA2_ae_chamfer_runs.csv
    outs:
      - reports/overview.ipynb:
          cache: false
      - reports/overview.html:
          cache: false
  report_ablations:
    cmd: >-
      diffslam report ablations -p results_path=metrics/ablations.csv
      -p references_path=metrics/references/${ablations.model}.csv -p gamma_dir=metrics/gamma
    deps:
      - src/diffslam/cpu_pin.py
      - notebooks/ablations.ipynb
      - src/diffslam/reports
      - src/diffslam/results
      - src/diffslam/experiments/catalogue.py
      - src/diffslam/experiments/declared.py
      - src/diffslam/experiments/gndnet/tables.py
      - src/diffslam/experiments/dslr/tables.py
      - src/diffslam/experiments/ae/tables.py
      - src/diffslam/experiments/slam_branch/tables.py
      - metrics/ablations.csv
      - metrics/references/${ablations.model}.csv
      - metrics/gamma/gndnet.json
      - metrics/gamma/ae.json
      - metrics/gamma/dslr.json
    outs:
      - reports/ablations.ipynb:
          cache: false
      - reports/ablations.html:
          cache: false

# Views for `dvc plots show` / `dvc plots diff`: every training curve with its model loss, SLAM loss and the
# `slam` column (1 on the epochs that applied the SLAM loss, 0 on the others), and the navigation trajectories
# (x/y in metres, one file per variant and seed). The curves carry no validation metric to plot.
plots:
  - metrics/curves/gndnet:
      x: epoch
      y: [loss_model, loss_slam, slam]
      title: GndNet training (slam = 1 on SLAM-loss epochs)
  - metrics/curves/ae:
      x: epoch
      y: [loss_model, loss_slam, slam]
      title: Range-image autoencoder training (slam = 1 on SLAM-loss epochs)
  - metrics/curves/dslr:
      x: epoch
      y: [loss_model, loss_slam, slam]
      title: DSLR training (slam = 1 on SLAM-loss epochs)
  - metrics/plots/trajectories:
      template: scatter
      x: x
      y: y
      title: Navigation trajectories (x, y in m)
