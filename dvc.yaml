# The whole pipeline: `dvc repro` (or `make repro`) regenerates every table of the paper.
# Stage commands call the `diffslam` console command of the project's virtual environment
# (`make repro` puts .venv/bin first on PATH; run `. .venv/bin/activate` before calling dvc yourself).
stages:
  # --- data (issue: foundation) ---
  prepare:
    cmd: diffslam prepare --params params.yaml --stats-out metrics/dataset.json
    deps:
      - src/diffslam/data
      - src/diffslam/config/data.py
    params:
      - data
    outs:
      - ${data.root}
      - metrics/dataset.json:
          cache: false
  # --- differentiable SLAM checks ---
  # --- GndNet: Table 1 ---
  # --- DSLR and AE_lidar: Tables 2, 3, 4, A1, A2 ---
  train_ae:
    matrix:
      variant: [baseline, slam]
      seed: ${ae.seeds}
    cmd: diffslam train ae --variant ${item.variant} --seed ${item.seed}
    deps:
      - ${data.root}/${ae.dataset}
      - src/diffslam/models/autoencoder.py
      - src/diffslam/tasks/autoencoder.py
      - src/diffslam/tasks/range_data.py
      - src/diffslam/tasks/range_losses.py
      - src/diffslam/tasks/range_preprocess.py
      - src/diffslam/tasks/range_task.py
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - ae
      - slam
      - runtime
    outs:
      - models/ae/${ae.dataset}/${item.variant}/seed${item.seed}
      - metrics/curves/ae/${ae.dataset}/${item.variant}/seed${item.seed}.csv:
          cache: false
  evaluate_ae:
    cmd: diffslam evaluate ae
    deps:
      - ${data.root}/${ae.dataset}
      - models/ae
      - src/diffslam/tasks/autoencoder.py
      - src/diffslam/tasks/range_losses.py
      - src/diffslam/metrics/chamfer.py
    params:
      - ae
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
  dslr_pretrain:
    matrix:
      dataset: ${dslr.datasets}
      seed: ${dslr.seeds}
    cmd: diffslam train dslr-pretrain --dataset ${item.dataset} --seed ${item.seed}
    deps:
      - ${data.root}/${item.dataset}
      - src/diffslam/models/autoencoder.py
      - src/diffslam/models/dslr.py
      - src/diffslam/tasks/dslr.py
      - src/diffslam/tasks/range_data.py
      - src/diffslam/tasks/range_losses.py
      - src/diffslam/tasks/range_preprocess.py
      - src/diffslam/tasks/range_task.py
      - src/diffslam/train
    params:
      - dslr
      - runtime
    outs:
      - models/dslr/${item.dataset}/pretrain/seed${item.seed}
      - metrics/curves/dslr/${item.dataset}/pretrain/seed${item.seed}_autoencoder.csv:
          cache: false
      - metrics/curves/dslr/${item.dataset}/pretrain/seed${item.seed}_discriminator.csv:
          cache: false
  train_dslr:
    matrix:
      dataset: ${dslr.datasets}
      variant: [baseline, slam]
      seed: ${dslr.seeds}
    cmd: diffslam train dslr --dataset ${item.dataset} --variant ${item.variant} --seed ${item.seed}
    deps:
      - ${data.root}/${item.dataset}
      - models/dslr/${item.dataset}/pretrain/seed${item.seed}
      - src/diffslam/models/dslr.py
      - src/diffslam/tasks/dslr.py
      - src/diffslam/tasks/range_task.py
      - src/diffslam/tasks/range_losses.py
      - src/diffslam/slam
      - src/diffslam/train
    params:
      - dslr
      - slam
      - runtime
    outs:
      - models/dslr/${item.dataset}/${item.variant}/seed${item.seed}
      - metrics/curves/dslr/${item.dataset}/${item.variant}/seed${item.seed}.csv:
          cache: false
  evaluate_dslr:
    cmd: diffslam evaluate dslr
    deps:
      - ${data.root}
      - models/dslr
      - src/diffslam/tasks/dslr_eval.py
      - src/diffslam/tasks/range_losses.py
      - src/diffslam/metrics/chamfer.py
    params:
      - dslr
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
    cmd: diffslam evaluate navigation
    deps:
      - ${data.root}
      - models/dslr
      - src/diffslam/navigation.py
      - src/diffslam/tasks/dslr_navigation.py
      - src/diffslam/metrics/trajectory.py
    params:
      - dslr
      - navigation
    outs:
      - metrics/trajectories:
          cache: false
      - metrics/navigation/kiss_icp.json:
          cache: false
      - tables/table3_dslr_slam.csv:
          cache: false
      - metrics/records/table3_dslr_slam.csv:
          cache: false
  # --- reports ---
