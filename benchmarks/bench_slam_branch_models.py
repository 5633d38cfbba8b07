"""Trained models' outputs as the `.npz` sequences that `bench_slam_branch.py --outputs DIR` reads.

    OMP_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/bench_slam_branch_models.py --out DIR
        [--params params.yaml] [--ae RUN] [--dslr RUN] [--gndnet RUN] [--tiny-epochs N --work DIR2] [--frames 12]

The first `--frames` scans of the first test sequence of each model's data set, the model's outputs next to
its targets, exactly as its SLAM branch sees them (built by `diffslam.experiments.slam_branch.outputs`, which
`diffslam evaluate slam-branch` runs the branch's odometry on):
  ae.npz      AE_lidar's reconstructions of the `ae.scans` images (run folder `--ae`, e.g.
              models/ae/carla64/baseline/seed0), targets the same images; weights: the target's returns.
  dslr.npz    DSLR's translations of the dynamic images (stage-3 run folder `--dslr`, e.g.
              models/dslr/carla64/baseline/seed0; the run's own data set), targets the paired static images.
  gndnet.npz  GndNet's SLAM scans (every `gndnet.frame_step`-th scan, the strided range images of the SLAM
              branch) with the predicted non-ground weights (run folder `--gndnet`), targets the same points
              with the true weights; `--frames` counts SLAM scans.
A model without a run folder is skipped, or with `--tiny-epochs N` trained first as a baseline of N epochs
on at most 64 training frames (AE, DSLR) into `--work`: a quick stand-in when no trained model is at hand.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from diffslam.config import DEFAULT_PARAMS
from diffslam.experiments.catalogue import Params, load_params
from diffslam.experiments.slam_branch.outputs import model_record
from diffslam.train import seed_everything


def _tiny(params: Params, epochs: int) -> Params:
    """`params` with every training schedule cut to `epochs` (>= 2) epochs and at most 64 frames (AE, DSLR);
    tiny models are trained as baselines, so their schedules' SLAM epochs only draw windows."""
    def cut(training):
        return training.model_copy(update={"epochs": epochs, "warmup_epochs": 0, "slam_every": 1})

    ae = params.ae.model_copy(update={"training": cut(params.ae.training), "max_train_frames": 64})
    dslr = params.dslr.model_copy(update={
        "training": cut(params.dslr.training), "max_train_frames": 64,
        "autoencoder": params.dslr.autoencoder.model_copy(update={"epochs": epochs}),
        "pair_discriminator": params.dslr.pair_discriminator.model_copy(update={"epochs": 1})})
    gndnet = params.gndnet.model_copy(update={"training": cut(params.gndnet.training)})
    return params.model_copy(update={"ae": ae, "dslr": dslr, "gndnet": gndnet})


def train_tiny(params: Params, model: str, work: Path) -> Path:
    """Train a tiny baseline `model` (ae, dslr or gndnet) into `work/model` and return its run folder."""
    out = work / model
    if model == "ae":
        from diffslam.experiments.ae.pipeline import train_autoencoder

        train_autoencoder(params.ae, params.range_images, params.slam, params.runtime, params.data.root, "baseline", 0,
                          out, work / "ae.csv")
    elif model == "dslr":
        from diffslam.experiments.dslr.pipeline import pretrain, train_adversarial

        dataset = params.dslr.datasets[0]
        sections = (params.dslr, params.range_images, params.slam, params.runtime, params.data.root)
        pretrain(*sections, dataset, 0, work / "dslr_pretrain", work / "dslr_pretrain.csv")
        train_adversarial(*sections, dataset, "baseline", 0, work / "dslr_pretrain", out, work / "dslr.csv")
    else:
        from diffslam.experiments.gndnet.pipeline import train_gndnet

        train_gndnet(params.gndnet, params.slam, params.runtime, params.data.root, "baseline", 0, out,
                     curves_path=work / "gndnet.csv")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default=str(DEFAULT_PARAMS))
    parser.add_argument("--out", type=Path, required=True, help="folder for the .npz files")
    parser.add_argument("--ae", type=Path, default=None)
    parser.add_argument("--dslr", type=Path, default=None)
    parser.add_argument("--gndnet", type=Path, default=None)
    parser.add_argument("--frames", type=int, default=12, help="scans per sequence (GndNet: SLAM scans)")
    parser.add_argument("--tiny-epochs", type=int, default=0, help="train models without a run folder (0: skip)")
    parser.add_argument("--work", type=Path, default=None, help="where tiny models are trained")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    params = load_params(args.params)
    params = params.model_copy(update={"runtime": params.runtime.model_copy(update={"device": "cpu"})})
    runs = {"ae": args.ae, "dslr": args.dslr, "gndnet": args.gndnet}
    if args.tiny_epochs > 0:
        if args.work is None or args.tiny_epochs < 2:
            parser.error("--tiny-epochs needs at least 2 epochs and --work")
        tiny = _tiny(params, args.tiny_epochs)
        for model, run in runs.items():
            if run is None:
                seed_everything(0)
                runs[model] = train_tiny(tiny, model, args.work)
                print(f"{model}: trained a tiny baseline ({args.tiny_epochs} epochs) into {runs[model]}")
    args.out.mkdir(parents=True, exist_ok=True)
    for model, run in runs.items():
        if run is None:
            print(f"{model}: no run folder, skipped")
            continue
        record = model_record(params.ae, params.gndnet, params.range_images, params.slam, params.data.root, model,
                              run, args.frames).npz()
        np.savez(args.out / f"{model}.npz", **record)
        print(f"{model}: {run} -> {args.out / f'{model}.npz'} points {record['points'].shape}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
