"""AE_lidar (Caccia et al.) with and without the SLAM loss: training, Chamfer evaluation, Tables 4 and A2.

The autoencoder reconstructs the 64-beam set's scans (`ae.scans`: the static scans by default, on which the
SLAM branch's odometry follows the motion; on the dynamic ones the traffic moving with the ego stalls it); the
SLAM variant adds gamma * L_slam between odometry on the reconstructions and on the input scans on the
schedule's epochs. Evaluation: DSLR's Chamfer distance per run on the validation run 08 and the
test runs 09-14 (Table A2), and Table 4's "avg 9-14" as the mean of runs 09-14, as its label says (the paper's
2.83 / 3.03 are the means of runs 08-14; both averages go to the metrics JSON). gamma (`gamma: auto`) is
chosen by the Chamfer distance on the validation block (the set's `val` split, run 08), which neither
variant trains on (`ae_steps`' validation, `diffslam.experiments.common.flow.select_gamma`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from diffslam.config.runtime import RuntimeParams
from diffslam.config.slam import SlamParams
from diffslam.data.benchmark import open_set
from diffslam.experiments.ae.config import AEModelParams, AEParams
from diffslam.experiments.ae.model import build_autoencoder
from diffslam.experiments.ae.tables import TABLES
from diffslam.experiments.common.flow import ModelSteps, train_run
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.common.paths import VARIANTS, run_dir
from diffslam.experiments.range_images.config import ModelParams, PreprocessParams, RangeImageParams
from diffslam.experiments.range_images.data import (
    RangeSequences,
    build_range_sequences,
    frames_per_sequence,
    load_sequences,
    normalising_scale,
)
from diffslam.experiments.range_images.losses import chamfer_per_scan
from diffslam.experiments.range_images.task import REFERENCES_FILE, RangeTask
from diffslam.results.records import RECORD_COLUMNS, write_results
from diffslam.train import gamma_file, load_model_state, load_weights, resolve_device
from diffslam.train.checkpoint import FINAL_MODEL, require_meta

log = logging.getLogger(__name__)
TABLE4_RUNS = ("09", "10", "11", "12", "13", "14")
GAMMA_FILE = gamma_file("ae")
"""Where the gamma-selection stage writes AE_lidar's chosen gamma (the default path of the SLAM runs)."""
PAPER_VARIANT = "ae_paper"
"""The row of the paper's autoencoder (`ae.model.arch: paper`, Caccia's vector code; baseline only), trained into
`<runs>/paper/seed<k>`: the floor of the paper's architecture beside the default's."""


def paper_params(ae: AEParams) -> AEParams:
    """The `ae` section with the paper's code (`ae.model.arch: paper`): the `ae_paper` runs."""
    return ae.model_copy(update={"model": ae.model.model_copy(update={"arch": "paper"})})


def scans_of(data: RangeSequences, which: str) -> torch.Tensor:
    """The dynamic or the static images of `data`."""
    return data.dynamic if which == "dynamic" else data.static


def load_training_data(ae: AEParams, pre: PreprocessParams, root: str | Path) -> RangeSequences:
    """The AE's training frames: the first frames of each training block of `ae.dataset` under the data
    root `root` (`data.root`), preprocessed by `pre` (`range_images.preprocess`) with a fresh scale."""
    bench = open_set(root, ae.dataset)
    names = list(bench.split("train"))
    each = frames_per_sequence(ae.max_train_frames, len(names))
    sequences = load_sequences(bench, names, each)
    scale = normalising_scale(sequences, pre, each)
    return build_range_sequences(sequences, bench.projection, pre.crop[ae.dataset], pre,
                                 scale, each)


def build_task(ae: AEParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path,
               device: torch.device) -> tuple[RangeTask, dict]:
    """The AE_lidar training task on its device (model freshly initialised from the current torch seed)
    and the metadata that rebuilds the model for evaluation. `ranges` is the `range_images` section
    (preprocessing, model, SLAM branch, augmentation), `slam` the shared `slam` section, `root` `data.root`."""
    data = load_training_data(ae, ranges.preprocess, root)
    height, width = data.dynamic.shape[-2:]
    model = build_autoencoder(height, width, ranges.model, ae.model).to(device)
    images = scans_of(data, ae.scans).to(device)
    meta = {"height": int(height), "width": int(width), "scale_m": data.layout.scale_m, "dataset": ae.dataset,
            "model": ranges.model.model_dump(), "code": ae.model.model_dump()}
    task = RangeTask(model, model, images, images, data, ae.training.batch_size, ranges.slam,
                     branch_slam_params(slam, ranges.slam), ranges.augment, ranges.reconstruction_loss)
    return task, meta


def ae_steps(ae: AEParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path) -> ModelSteps:
    """AE_lidar's part of the experiment flow (`diffslam.experiments.common.flow`): the task of `build_task`
    and the validation Chamfer distance at its training scale; the sections are `build_task`'s."""

    def validation(task: RangeTask, meta: dict, device: torch.device) -> Callable[[torch.nn.Module], float]:
        return validation_chamfer(ae, ranges.preprocess, root, meta["scale_m"])

    return ModelSteps(name="ae", label="ae", training=ae.training,
                      build_task=partial(build_task, ae, ranges, slam, root), references=REFERENCES_FILE,
                      validation=validation, metric_name="chamfer")


def train_autoencoder(ae: AEParams, ranges: RangeImageParams, slam: SlamParams, runtime: RuntimeParams,
                      root: str | Path, variant: str, seed: int, out: str | Path, curves_path: str | Path,
                      resume: bool = False, gamma_path: str | Path = GAMMA_FILE,
                      timings_path: str | Path | None = None) -> Path:
    """Train AE_lidar (`variant` baseline or slam) with `seed` into the run folder `out` (`flow.train_run`),
    its curves to `curves_path` (wall times to `timings_path`); returns `out`. The sections are `build_task`'s
    and `runtime` (the device); the SLAM variant reads `gamma: auto` from `gamma_path`."""
    return train_run(ae_steps(ae, ranges, slam, root), runtime, variant, seed, out, curves_path=curves_path,
                     timings_path=timings_path, resume=resume, gamma_path=gamma_path).out_dir


def validation_chamfer(ae: AEParams, pre: PreprocessParams, root: str | Path,
                       scale_m: float) -> Callable[[torch.nn.Module], float]:
    """The validation block's metric: the mean Chamfer distance of the reconstructions of the first
    `ae.max_eval_frames` frames of each run of the set's `val` split, preprocessed by `pre` with the training
    scale `scale_m` (metres per unit)."""
    bench = open_set(root, ae.dataset)
    names = list(bench.split("val"))
    data = build_range_sequences(load_sequences(bench, names, ae.max_eval_frames), bench.projection,
                                 pre.crop[ae.dataset], pre, scale_m, ae.max_eval_frames)
    images = scans_of(data, ae.scans)

    def chamfer(model: torch.nn.Module) -> float:
        was_training = model.training
        model.eval()
        value = float(np.mean(chamfer_per_scan(reconstruct(model, images), images, data.layout)))
        model.train(was_training)
        return value

    return chamfer


def load_autoencoder(folder: str | Path, device: torch.device) -> tuple[torch.nn.Module, dict]:
    """The trained model of a run folder (in eval mode) and its metadata (runs written before the feature-map
    code existed hold no `code` entry and are the paper's)."""
    state, meta = load_model_state(folder, device)
    require_meta(meta, ("height", "width", "scale_m", "model"), Path(folder) / FINAL_MODEL, "range-image autoencoder")
    code = AEModelParams(**meta.get("code", {"arch": "paper"}))
    model = build_autoencoder(meta["height"], meta["width"], ModelParams(**meta["model"]), code).to(device)
    load_weights(model, state, Path(folder) / FINAL_MODEL)
    return model.eval(), meta


@torch.no_grad()
def reconstruct(model: torch.nn.Module, images: torch.Tensor, batch_size: int = 32) -> torch.Tensor:
    """Apply `model` to (N, 2, h, w) images in chunks; returns predictions on the input's device."""
    device = next(model.parameters()).device
    return torch.cat([model(chunk.to(device)).to(images.device) for chunk in images.split(batch_size)])


def evaluation_runs(bench) -> list[str]:
    """Table A2's runs: the validation block and the test blocks."""
    return [*bench.split("val"), *bench.split("test")]


def evaluate_autoencoder(ae: AEParams, pre: PreprocessParams, runtime: RuntimeParams, root: str | Path,
                         runs_root: str | Path) -> pd.DataFrame:
    """Per-seed Chamfer records (table tableA2, runs 08..14, and table4 avg_9_14) of every trained run under
    `runs_root` (`<runs_root>/<variant>/seed<k>/`, e.g. models/ae/carla64), and of the paper's autoencoder
    (`ae_paper`) from `<runs_root>/paper/seed<k>/`, on `ae.dataset` under `root` (`data.root`) preprocessed by
    `pre` (`range_images.preprocess`)."""
    device = resolve_device(runtime)
    bench = open_set(root, ae.dataset)
    runs = evaluation_runs(bench)
    sequences = load_sequences(bench, runs, ae.max_eval_frames)
    rows = []
    for variant, folder in (*((v, v) for v in VARIANTS), (PAPER_VARIANT, "paper")):
        for seed in ae.seeds:
            model, meta = load_autoencoder(run_dir(runs_root, folder, seed), device)
            data = build_range_sequences(sequences, bench.projection, pre.crop[ae.dataset], pre,
                                         meta["scale_m"], ae.max_eval_frames)
            rows += chamfer_rows(data, runs, ae.scans, ae.dataset, partial(reconstruct, model),
                                 variant, seed)
    return pd.DataFrame(rows, columns=RECORD_COLUMNS)


def chamfer_rows(data: RangeSequences, runs: list[str], scans: str, dataset: str, predict, variant: str,
                 seed: int) -> list[tuple]:
    """Records (KEY + seed + value) of Tables A2 (per run) and 4 (avg_9_14) for one predictor:
    `predict(images) -> images` reconstructs a run's (N, 2, h, w) `scans` ('dynamic' or 'static') images."""
    rows, per_run = [], {}
    for name in runs:
        dynamic, static, _ = data.sequence(name)
        images = dynamic if scans == "dynamic" else static
        per_run[name] = float(np.mean(chamfer_per_scan(predict(images), images, data.layout)))
        rows.append(("tableA2", dataset, name, "chamfer", variant, seed, per_run[name]))
    label_runs = [r for r in TABLE4_RUNS if r in per_run]
    rows.append(("table4", dataset, "avg_9_14", "chamfer", variant, seed,
                 float(np.mean([per_run[r] for r in label_runs]))))
    log.info("ae %s seed%d: Chamfer per run %s", variant, seed, per_run)
    return rows


def chamfer_summary(records: pd.DataFrame) -> dict:
    """Metrics JSON of the AE evaluation: per variant and seed the Chamfer per run, the mean of runs 09-14
    (Table 4's label) and of runs 08-14 (what the paper's 2.83 / 3.03 average)."""
    per_run = records[records["table"] == "tableA2"]
    out: dict = {"note": "Table 4 is labelled 'avg 9-14' but the paper's values (2.83 with SLAM, 3.03 without) are "
                         "the means of runs 08-14; table4 averages runs 09-14 as labelled, avg_8_14 is given here.",
                 "chamfer": "DSLR's: sum of squared nearest-neighbour distances both ways, normalised units"}
    for variant, group in per_run.groupby("variant"):
        seeds = {}
        for seed, g in group.groupby("seed"):
            runs = dict(zip(g["run"], g["value"], strict=True))
            seeds[f"seed{seed}"] = {"per_run": runs,
                                    "avg_9_14": float(np.mean([v for r, v in runs.items() if r in TABLE4_RUNS])),
                                    "avg_8_14": float(np.mean(list(runs.values())))}
        out[variant] = seeds
    return out


def write_autoencoder_tables(records: pd.DataFrame, tables_root: str | Path,
                             records_root: str | Path) -> dict[str, pd.DataFrame]:
    """tables/table4_ae_chamfer.csv and tables/tableA2_ae_chamfer_runs.csv with their per-seed records."""
    out = {}
    for spec in TABLES:
        out[spec.name] = write_results(records[records["table"] == spec.name].reset_index(drop=True),
                                       Path(tables_root) / f"{spec.stem}.csv", Path(records_root) / f"{spec.stem}.csv",
                                       (spec,))
    return out
