"""GndNet end to end: train a variant/seed, evaluate a run on the test split, write Table 1.

Python entry points for the DVC stages and for ablations with modified params:

    train_gndnet(params.gndnet, params.slam, params.runtime, params.data.root, "slam", seed=0,
                 out_dir="models/gndnet/slam/seed0", curves_path=...)  -> FitResult
    evaluate_gndnet(params.gndnet, params.runtime, params.data.root, "models/gndnet/slam/seed0",
                    out_json="metrics/gndnet/slam_seed0.json")  -> dict
    write_table1(["metrics/gndnet/slam_seed0.json", ...], "tables/table1_gndnet.csv",
                 "metrics/records/table1_gndnet.csv")  -> long-form DataFrame

`gndnet_steps` is GndNet's part of the experiment flow (`diffslam.experiments.common.flow`: training and gamma
selection). The functions receive the `gndnet` section and the shared sections they read (`slam`, `runtime`) or
plain values (`data.root`), as the commands unpack them. The data set is `gndnet.dataset` under `data.root`
(default: the synthetic SemanticKITTI stand-in `kitti`); the table keys stay those of the paper (dataset
"semantickitti", run "test") so the `paper` column fills, and every metrics JSON records which data really ran.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import torch
from tqdm import tqdm

from diffslam.atomic import write_json
from diffslam.config.runtime import RuntimeParams
from diffslam.config.slam import SlamParams
from diffslam.data.benchmark import BenchmarkSet, open_set
from diffslam.errors import DataError
from diffslam.experiments.common.flow import ModelSteps, train_run
from diffslam.experiments.gndnet.config import GndNetParams
from diffslam.experiments.gndnet.evaluation import METRICS, evaluate_frames, summarise
from diffslam.experiments.gndnet.frames import GroundFrame, frames_from_sequence, model_grid, pillar_batch
from diffslam.experiments.gndnet.tables import TABLES
from diffslam.experiments.gndnet.task import REFERENCES_FILE, GndNetTask
from diffslam.models.gndnet import GndNet
from diffslam.results.records import write_results
from diffslam.train import FitResult, gamma_file, load_model_state, load_weights, resolve_device, seed_everything
from diffslam.train.checkpoint import FINAL_MODEL

log = logging.getLogger(__name__)

GAMMA_FILE = gamma_file("gndnet")
"""Where the gamma-selection stage writes GndNet's chosen gamma (the default path of the SLAM runs)."""
TABLE_KEY = {"table": "table1", "dataset": "semantickitti", "run": "test"}


def open_gndnet_set(gndnet: GndNetParams, root: str | Path) -> BenchmarkSet:
    """The prepared set GndNet trains and tests on: `gndnet.dataset` under the data root `root` (`data.root`)."""
    return open_set(root, gndnet.dataset)


def load_frames(bset: BenchmarkSet, names: list[str], gndnet: GndNetParams, step: int,
                device: torch.device) -> tuple[list[GroundFrame], list[tuple[int, int]]]:
    """Every `step`-th frame of the sequences `names`, and each sequence's (first, stop) span in the list."""
    frames: list[GroundFrame] = []
    spans = []
    for name in tqdm(names, desc=f"load {bset.name}", unit="seq"):
        new = frames_from_sequence(bset.load(name), bset.grid, gndnet.grid, step, device)
        spans.append((len(frames), len(frames) + len(new)))
        frames += new
    if not frames:
        raise DataError(f"{bset.path}: no frames in sequences {names}")
    return frames, spans


def gndnet_splits(bset: BenchmarkSet, gndnet: GndNetParams) -> dict[str, list[str]]:
    """The sequences of each role: "train" (the set's train split less `val_sequences`), "val" and "test".
    The same for both variants and for the gamma-selection stage; `DataError` when a validation sequence is
    not in the train split or nothing is left to train on."""
    train = list(bset.split("train"))
    val = list(gndnet.val_sequences)
    missing = [name for name in val if name not in train]
    if missing:
        raise DataError(f"{bset.path}: gndnet.val_sequences {missing} are not in the train split {train}")
    kept = [name for name in train if name not in val]
    if not kept:
        raise DataError(f"{bset.path}: gndnet.val_sequences {val} leave no training sequence of {train}")
    return {"train": kept, "val": val, "test": list(bset.split("test"))}


def data_record(bset: BenchmarkSet, split: str, sequences: list[str]) -> dict:
    """Which data really ran: the set, its source (synthetic or a real format), the role and its sequences."""
    return {"set": bset.name, "source": bset.meta.get("source", "unknown"), "path": str(bset.path),
            "split": split, "sequences": sequences}


def build_task(gndnet: GndNetParams, slam: SlamParams, root: str | Path,
               device: torch.device) -> tuple[GndNetTask, BenchmarkSet]:
    """The training task on the training sequences (`gndnet_splits`, every `frame_step`-th scan) of the set
    under `root`, its SLAM branch from the shared `slam` section, model built from the current torch seed
    (call `seed_everything` first)."""
    bset = open_gndnet_set(gndnet, root)
    names = gndnet_splits(bset, gndnet)["train"]
    frames, spans = load_frames(bset, names, gndnet, gndnet.frame_step, device)
    log.info("gndnet: %d training frames (every %d-th scan) of %d sequences on %s", len(frames),
             gndnet.frame_step, len(spans), device)
    return GndNetTask(gndnet, slam, frames, spans, bset.projection), bset


def gndnet_steps(gndnet: GndNetParams, slam: SlamParams, root: str | Path) -> ModelSteps:
    """GndNet's part of the experiment flow (`diffslam.experiments.common.flow`): the task of `build_task` with
    the run metadata, and the validation MSE; the sections are `build_task`'s."""

    def task_and_meta(device: torch.device) -> tuple[GndNetTask, dict]:
        task, bset = build_task(gndnet, slam, root, device)
        meta = {"model": "gndnet", "variant": None,  # set by the flow; here to keep its place after "model"
                "gndnet": gndnet.model_dump(),
                "slam": task.slam_params.model_dump(),  # as the branch resolved it (GndNet's own association)
                "data": data_record(bset, "train", gndnet_splits(bset, gndnet)["train"]),
                "train_frames": len(task.frames)}
        return task, meta

    return ModelSteps(name="gndnet", label="gndnet", training=gndnet.training, build_task=task_and_meta,
                      references=REFERENCES_FILE,
                      validation=lambda task, meta, device: validation_mse(gndnet, root, device), metric_name="mse")


def train_gndnet(gndnet: GndNetParams, slam: SlamParams, runtime: RuntimeParams, root: str | Path, variant: str,
                 seed: int, out_dir: str | Path, *, curves_path: str | Path | None = None,
                 timings_path: str | Path | None = None, resume: bool = False,
                 gamma_path: str | Path = GAMMA_FILE) -> FitResult:
    """Train GndNet `variant` ("baseline" or "slam") with `seed` into `out_dir` (`flow.train_run`; sections as
    `build_task`'s, `runtime` the device); the SLAM variant reads `gamma: auto` from `gamma_path`."""
    return train_run(gndnet_steps(gndnet, slam, root), runtime, variant, seed, out_dir, curves_path=curves_path,
                     timings_path=timings_path, resume=resume, gamma_path=gamma_path)


def validation_mse(gndnet: GndNetParams, root: str | Path, device: torch.device) -> Callable[[torch.nn.Module], float]:
    """The validation block's metric: GndNet's MSE over every frame of `gndnet.val_sequences` (set under `root`)."""
    bset = open_gndnet_set(gndnet, root)
    frames, _ = load_frames(bset, gndnet_splits(bset, gndnet)["val"], gndnet, 1, device)

    @torch.no_grad()
    def mse(model: torch.nn.Module) -> float:
        was_training = model.training
        model.eval()
        table = evaluate_frames(lambda fs: model(pillar_batch(fs, gndnet.grid)), frames, model_grid(gndnet.grid),
                                gndnet.selection.tau)
        model.train(was_training)
        return summarise(table)["mse"]

    return mse


def slam_gradient_check(gndnet: GndNetParams, slam: SlamParams, runtime: RuntimeParams, root: str | Path,
                        windows: int = 4, out_json: str | Path | None = None) -> dict:
    """|dL_slam / d elevation| of the seeded, untrained model on the first `windows` training windows, with soft
    and with hard non-ground selection: the hard (paper's) threshold gives exactly zero, the soft one does not.
    The sections are `train_gndnet`'s."""
    device = resolve_device(runtime)
    result: dict = {"windows": windows, "data": None, "selection": {}}
    for mode in ("soft", "hard"):
        selected = gndnet.model_copy(update={"selection": gndnet.selection.model_copy(update={"mode": mode})})
        seed_everything(0)
        task, bset = build_task(selected, slam, root, device)
        result["data"] = data_record(bset, "train", gndnet_splits(bset, gndnet)["train"])
        norms = []
        for window in task.windows()[:windows]:
            pred = task.predict([task.frames[i] for i in window])
            loss = task.slam_term(window, pred)
            (grad,) = torch.autograd.grad(loss, pred)
            norms.append({"l_slam": float(loss.detach()), "grad_norm": float(grad.norm()),
                          "grad_abs_max": float(grad.abs().max())})
        result["selection"][mode] = {"per_window": norms, "grad_norm_mean": sum(n["grad_norm"] for n in norms)
                                     / max(len(norms), 1)}
    if out_json is not None:
        write_json(out_json, result)
    return result


def load_gndnet(run_dir: str | Path, device: torch.device) -> tuple[GndNet, GndNetParams, dict]:
    """A trained GndNet (eval mode), the gndnet params it was trained with, and its run metadata."""
    state, meta = load_model_state(run_dir, device)
    if meta.get("model") != "gndnet":
        raise DataError(f"{run_dir}: not a GndNet run (model '{meta.get('model')}')")
    gndnet = GndNetParams.model_validate(meta["gndnet"])
    model = GndNet(gndnet.model).to(device)
    load_weights(model, state, Path(run_dir) / FINAL_MODEL)
    return model.eval(), gndnet, meta


def _finite_prediction(model: GndNet, frames: list, gndnet: GndNetParams, run_dir: str | Path) -> torch.Tensor:
    """The model's (B, nx, ny) elevation of `frames`; `DataError` naming the run when it holds NaN or inf (a
    diverged model would otherwise be scored on the frames whose metrics happen to stay finite)."""
    pred = model(pillar_batch(frames, gndnet.grid))
    if not torch.isfinite(pred).all():
        raise DataError(f"{run_dir}: the model predicts NaN or inf elevation for {frames[0].source}: not evaluated")
    return pred


def evaluate_gndnet(section: GndNetParams, runtime: RuntimeParams, root: str | Path, run_dir: str | Path,
                    out_json: str | Path | None = None) -> dict:
    """GndNet's protocol on every frame of the test split of `section.dataset` under `root` (the run's own
    gndnet params for the model and the frames); the summary (and per-sequence means) as a dict, written to
    `out_json` when given."""
    device = resolve_device(runtime)
    model, gndnet, meta = load_gndnet(run_dir, device)
    bset = open_gndnet_set(section, root)
    per_frame = []
    for name in bset.split("test"):
        frames, _ = load_frames(bset, [name], gndnet, 1, device)
        per_frame.append(evaluate_frames(lambda fs: _finite_prediction(model, fs, gndnet, run_dir), frames,
                                         model_grid(gndnet.grid), gndnet.selection.tau))
    table = pd.concat(per_frame, ignore_index=True)
    table["sequence"] = table["source"].str.split("/").str[0]
    result = {
        "variant": meta["variant"], "seed": meta["seed"], "run_dir": str(run_dir),
        "metrics": summarise(table),
        "per_sequence": {seq: summarise(group) for seq, group in table.groupby("sequence")},
        "data": data_record(bset, "test", bset.split("test")), "train_data": meta["data"],
        "train_frames": meta["train_frames"],
        "protocol": {"tau_m": gndnet.selection.tau, "mse": "over cells holding true ground points, m^2",
                     "segmentation": "ground class per frame, averaged over frames"},
    }
    if out_json is not None:
        write_json(out_json, result)
        log.info("gndnet: evaluation of %s written to %s", run_dir, out_json)
    return result


def table1_records(results: list[dict]) -> pd.DataFrame:
    """Per-seed records of Table 1 (columns KEY + seed + value) from evaluation results."""
    rows = [{**TABLE_KEY, "metric": m, "variant": r["variant"], "seed": r["seed"], "value": r["metrics"][m]}
            for r in results for m in (*METRICS, "frames")]
    return pd.DataFrame(rows)


def write_table1(metric_files: list[str | Path], table_path: str | Path, records_path: str | Path,
                 references: pd.DataFrame | None = None) -> pd.DataFrame:
    """Aggregate evaluation JSONs over seeds into the long-form Table 1 and its per-seed records, with the
    reference predictors' records (`gndnet.references`) as further variants when given."""
    results = []
    for path in metric_files:
        try:
            results.append(json.loads(Path(path).read_text()))
        except (OSError, json.JSONDecodeError) as err:
            raise DataError(f"{path}: cannot read GndNet metrics: {err}") from None
    if not results:
        raise DataError("table1: no GndNet metrics files given")
    records = table1_records(results)
    if references is not None:
        records = pd.concat([records, references], ignore_index=True)
    return write_results(records, table_path, records_path, TABLES)
