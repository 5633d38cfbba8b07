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
  dataset_report:
    cmd: >-
      papermill -k python3 --log-output --no-progress-bar notebooks/dataset.ipynb reports/dataset.ipynb
      -p root ${data.root} -p stats_path metrics/dataset.json && jupyter nbconvert --to html reports/dataset.ipynb
    deps:
      - notebooks/dataset.ipynb
      - ${data.root}
      - metrics/dataset.json
    outs:
      - reports/dataset.ipynb:
          cache: false
      - reports/dataset.html:
          cache: false
  # --- differentiable SLAM checks ---
  # --- GndNet: Table 1 ---
  train_gndnet:
    matrix:
      variant:
        - baseline
        - slam
      seed: ${gndnet.seeds}
    cmd: >-
      diffslam train gndnet --variant ${item.variant} --seed ${item.seed}
      --out models/gndnet/${item.variant}/seed${item.seed}
      --curves metrics/curves/gndnet/${item.variant}_seed${item.seed}.csv
    deps:
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/models/gndnet.py
      - src/diffslam/models/pillars.py
      - src/diffslam/tasks/gndnet.py
      - src/diffslam/tasks/ground_frames.py
      - src/diffslam/tasks/gndnet_pipeline.py
      - src/diffslam/slam
      - src/diffslam/train
    params:  # every gndnet key but seeds, so that adding a seed trains only the new runs
      - gndnet.dataset
      - gndnet.frame_step
      - gndnet.grid
      - gndnet.model
      - gndnet.loss
      - gndnet.selection
      - gndnet.slam
      - gndnet.training
      - slam
      - runtime
    outs:
      - models/gndnet/${item.variant}/seed${item.seed}
    plots:
      - metrics/curves/gndnet/${item.variant}_seed${item.seed}.csv:
          cache: false
          x: epoch
          y: loss_total
  evaluate_gndnet:
    matrix:
      variant:
        - baseline
        - slam
      seed: ${gndnet.seeds}
    cmd: >-
      diffslam evaluate gndnet --run models/gndnet/${item.variant}/seed${item.seed}
      --out metrics/gndnet/${item.variant}_seed${item.seed}.json
    deps:
      - ${data.root}/${gndnet.dataset}
      - models/gndnet/${item.variant}/seed${item.seed}
      - src/diffslam/tasks/gndnet_eval.py
      - src/diffslam/metrics/ground.py
      - src/diffslam/tasks/ground_frames.py
      - src/diffslam/tasks/gndnet_pipeline.py
    params:
      - gndnet.dataset
      - runtime
    metrics:
      - metrics/gndnet/${item.variant}_seed${item.seed}.json:
          cache: false
  gndnet_slam_gradient:
    cmd: diffslam gndnet-gradient --out metrics/gndnet_slam_gradient.json
    deps:
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/tasks/gndnet.py
      - src/diffslam/tasks/gndnet_pipeline.py
      - src/diffslam/slam
    params:
      - gndnet
      - slam
      - runtime
    metrics:
      - metrics/gndnet_slam_gradient.json:
          cache: false
  table1_gndnet:
    cmd: >-
      diffslam table1 --metrics-dir metrics/gndnet --out tables/table1_gndnet.csv
      --records metrics/records/table1_gndnet.csv
    deps:
      - metrics/gndnet
      - src/diffslam/tasks/gndnet_pipeline.py
      - src/diffslam/tables.py
      - src/diffslam/paper.py
    params:
      - gndnet.seeds
    outs:
      - tables/table1_gndnet.csv:
          cache: false
      - metrics/records/table1_gndnet.csv:
          cache: false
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
  # Each report notebook is executed by papermill (its `parameters` cell gets the paths) and exported to HTML.
  # The notebooks read only tables, per-seed records, curves, trajectories and figure samples (no training).
  ablations:
    cmd: diffslam ablate --params params.yaml --out metrics/ablations.csv --models models/ablations
    deps:
      - ${data.root}/${gndnet.dataset}
      - src/diffslam/ablations.py
      - src/diffslam/tasks
      - src/diffslam/models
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
  figures:
    cmd: >-
      diffslam figures gndnet --baseline models/gndnet/baseline/seed${gndnet.seeds[0]}
      --slam models/gndnet/slam/seed${gndnet.seeds[0]} --out reports/figures/gndnet_elevation.npz
      && diffslam figures dslr --dataset ${dslr.datasets[0]}
      --baseline models/dslr/${dslr.datasets[0]}/baseline/seed${dslr.seeds[0]}
      --slam models/dslr/${dslr.datasets[0]}/slam/seed${dslr.seeds[0]} --out reports/figures/dslr_range_images.npz
      && diffslam figures ae --baseline models/ae/${ae.dataset}/baseline/seed${ae.seeds[0]}
      --slam models/ae/${ae.dataset}/slam/seed${ae.seeds[0]} --out reports/figures/ae_range_images.npz
    deps:
      - ${data.root}/${gndnet.dataset}
      - ${data.root}/${dslr.datasets[0]}
      - ${data.root}/${ae.dataset}
      - models/gndnet/baseline/seed${gndnet.seeds[0]}
      - models/gndnet/slam/seed${gndnet.seeds[0]}
      - models/dslr/${dslr.datasets[0]}/baseline/seed${dslr.seeds[0]}
      - models/dslr/${dslr.datasets[0]}/slam/seed${dslr.seeds[0]}
      - models/ae/${ae.dataset}/baseline/seed${ae.seeds[0]}
      - models/ae/${ae.dataset}/slam/seed${ae.seeds[0]}
      - src/diffslam/reports/samples.py
    params:
      - gndnet.dataset
      - dslr.preprocess
      - ae.preprocess
      - ae.scans
    outs:
      - reports/figures/gndnet_elevation.npz:
          cache: false
      - reports/figures/dslr_range_images.npz:
          cache: false
      - reports/figures/ae_range_images.npz:
          cache: false
  report_table1:
    cmd: >-
      papermill -k python3 --log-output --no-progress-bar notebooks/table1_gndnet.ipynb reports/table1_gndnet.ipynb
      -p table_path tables/table1_gndnet.csv -p records_path metrics/records/table1_gndnet.csv
      -p seed ${gndnet.seeds[0]} && jupyter nbconvert --to html reports/table1_gndnet.ipynb
    deps:
      - notebooks/table1_gndnet.ipynb
      - src/diffslam/reports
      - tables/table1_gndnet.csv
      - metrics/records/table1_gndnet.csv
      - metrics/curves/gndnet
      - reports/figures/gndnet_elevation.npz
    outs:
      - reports/table1_gndnet.ipynb:
          cache: false
      - reports/table1_gndnet.html:
          cache: false
  report_table2:
    cmd: >-
      papermill -k python3 --log-output --no-progress-bar notebooks/table2_dslr.ipynb reports/table2_dslr.ipynb
      -p table2_path tables/table2_dslr_chamfer.csv -p tableA1_path tables/tableA1_dslr_chamfer_runs.csv
      -p seed ${dslr.seeds[0]} && jupyter nbconvert --to html reports/table2_dslr.ipynb
    deps:
      - notebooks/table2_dslr.ipynb
      - src/diffslam/reports
      - tables/table2_dslr_chamfer.csv
      - tables/tableA1_dslr_chamfer_runs.csv
      - metrics/records/table2_dslr_chamfer.csv
      - metrics/records/tableA1_dslr_chamfer_runs.csv
      - metrics/curves/dslr
      - reports/figures/dslr_range_images.npz
    outs:
      - reports/table2_dslr.ipynb:
          cache: false
      - reports/table2_dslr.html:
          cache: false
  report_table3:
    cmd: >-
      papermill -k python3 --log-output --no-progress-bar notebooks/table3_navigation.ipynb
      reports/table3_navigation.ipynb -p table_path tables/table3_dslr_slam.csv -p seed ${dslr.seeds[0]}
      && jupyter nbconvert --to html reports/table3_navigation.ipynb
    deps:
      - notebooks/table3_navigation.ipynb
      - src/diffslam/reports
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
      papermill -k python3 --log-output --no-progress-bar notebooks/table4_ae.ipynb reports/table4_ae.ipynb
      -p table4_path tables/table4_ae_chamfer.csv -p tableA2_path tables/tableA2_ae_chamfer_runs.csv
      -p seed ${ae.seeds[0]} && jupyter nbconvert --to html reports/table4_ae.ipynb
    deps:
      - notebooks/table4_ae.ipynb
      - src/diffslam/reports
      - tables/table4_ae_chamfer.csv
      - tables/tableA2_ae_chamfer_runs.csv
      - metrics/records/table4_ae_chamfer.csv
      - metrics/records/tableA2_ae_chamfer_runs.csv
      - metrics/curves/ae
      - reports/figures/ae_range_images.npz
    outs:
      - reports/table4_ae.ipynb:
          cache: false
      - reports/table4_ae.html:
          cache: false
  report_overview:
    cmd: >-
      papermill -k python3 --log-output --no-progress-bar notebooks/overview.ipynb reports/overview.ipynb
      && jupyter nbconvert --to html reports/overview.ipynb
    deps:
      - notebooks/overview.ipynb
      - src/diffslam/reports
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
      papermill -k python3 --log-output --no-progress-bar notebooks/ablations.ipynb reports/ablations.ipynb
      -p results_path metrics/ablations.csv
      && jupyter nbconvert --to html reports/ablations.ipynb
    deps:
      - notebooks/ablations.ipynb
      - src/diffslam/reports
      - metrics/ablations.csv
    outs:
      - reports/ablations.ipynb:
          cache: false
      - reports/ablations.html:
          cache: false
