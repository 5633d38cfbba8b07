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
  # --- reports ---
