"""DSLR with and without the SLAM loss: its three training stages on a paired (dynamic, static) set.

Stage 1 (`pretrain`, shared by both variants of a seed): the autoencoder on static and dynamic scans
(`range_images.reconstruction_loss`, L1 in the paper).
Stage 2 (`pretrain`): the pair discriminator on the frozen autoencoder's latents, (static_i, static_j) -> 1 and
(static_i, dynamic_j) -> 0 (BCE). Stage 3 (`train_adversarial`, per variant, the experiment flow on
`adversarial_steps`): the dynamic-scan encoder, from the autoencoder's encoder, with the decoder and discriminator
frozen; L_model = the reconstruction loss of (decoded, paired static) + adversarial_weight * BCE(D(static partner,
code), 1); the SLAM variant adds gamma * L_slam between odometry on the translated windows and on the paired static
windows, on the schedule's epochs (warm-up, every k-th).
Splits: CARLA-64 / ARD-16 train on `train` and test on `test`; KITTI trains on every sequence but 08 and tests
on 08, as the paper.

The functions take the `dslr` section and the shared sections they read (`range_images`, `slam`, `runtime`) or
plain values (`data.root`), never the whole `Params`: the commands (`experiment.py`) unpack it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import torch
from torch import nn

from diffslam.config.runtime import RuntimeParams
from diffslam.config.slam import SlamParams
from diffslam.data.benchmark import open_set
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.common.flow import ModelSteps, train_run
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.dslr.config import DiscriminatorParams, DSLRModelParams, DSLRParams
from diffslam.experiments.range_images.config import ModelParams, PreprocessParams, RangeImageParams
from diffslam.experiments.range_images.data import (
    RangeSequences,
    build_range_sequences,
    frames_per_sequence,
    load_sequences,
    normalising_scale,
)
from diffslam.experiments.range_images.losses import reconstruction_loss
from diffslam.experiments.range_images.task import REFERENCES_FILE, RangeTask
from diffslam.models.autoencoder import RangeAutoencoder
from diffslam.models.dslr import DSLR, InpaintingDSLR, PairDiscriminator
from diffslam.models.inpainting import MaskedInpainter, compose, drop_invalid, dynamic_mask_target
from diffslam.train import checkpoint, fit, gamma_file, load_model_state, load_weights, resolve_device, seed_everything

KITTI_TEST = "08"
GAMMA_FILE = gamma_file("dslr")
"""Where DSLR's gamma-selection stage writes its chosen gamma (the default path of the SLAM runs)."""
TRANSLATOR = "dslr.pt"


def dslr_splits(bench, dataset: str) -> tuple[list[str], list[str]]:
    """(training sequences, test sequences) of DSLR on `dataset`."""
    if dataset == "kitti":
        names = sorted({*bench.split("train"), *bench.split("test")})
        if KITTI_TEST not in names:
            raise DataError(f"kitti: sequence {KITTI_TEST} (DSLR's test sequence) is not in the set")
        return [n for n in names if n != KITTI_TEST], [KITTI_TEST]
    return list(bench.split("train")), list(bench.split("test"))


def load_dslr_training(dslr: DSLRParams, pre: PreprocessParams, root: str | Path, dataset: str) -> RangeSequences:
    """The training frames of `dataset` under the data root `root` (`data.root`): the first of
    `dslr.max_train_frames` frames of each training sequence, preprocessed by `pre` (`range_images.preprocess`)
    with a fresh scale."""
    if dataset not in pre.crop:
        raise ParamsError(f"range_images.preprocess.crop: no crop for dataset '{dataset}'")
    bench = open_set(root, dataset)
    names, _ = dslr_splits(bench, dataset)
    each = frames_per_sequence(dslr.max_train_frames, len(names))
    sequences = load_sequences(bench, names, each)
    scale = normalising_scale(sequences, pre, each)
    return build_range_sequences(sequences, bench.projection, pre.crop[dataset], pre,
                                 scale, each)


class DiscriminatorTask:
    """Stage 2: trains `model` (the pair discriminator) on latents of the frozen `autoencoder`."""

    def __init__(self, model: PairDiscriminator, autoencoder: RangeAutoencoder, dynamic: torch.Tensor,
                 static: torch.Tensor, batch_size: int):
        self.model, self.autoencoder = model, autoencoder
        self.dynamic, self.static, self.batch_size = dynamic, static, batch_size
        self.bce = nn.BCEWithLogitsLoss()

    def batches(self, slam: bool, generator: torch.Generator):
        count = self.static.shape[0]
        order = torch.randperm(count, generator=generator)
        partners = torch.randperm(count, generator=generator)
        for frames, other in zip(order.split(self.batch_size), partners.split(self.batch_size), strict=True):
            yield {"frames": frames, "partners": other}

    def losses(self, batch: dict, slam: bool) -> dict[str, torch.Tensor]:
        device = self.static.device
        frames, partners = batch["frames"].to(device), batch["partners"].to(device)
        with torch.no_grad():
            anchor = self.autoencoder.encode(self.static[frames])
            static_code = self.autoencoder.encode(self.static[partners])
            dynamic_code = self.autoencoder.encode(self.dynamic[partners])
        pos, neg = self.model(anchor, static_code), self.model(anchor, dynamic_code)
        loss = self.bce(pos, torch.ones_like(pos)) + self.bce(neg, torch.zeros_like(neg))
        accuracy = ((pos > 0).float().mean() + (neg < 0).float().mean()) / 2
        return {"model": loss, "accuracy": accuracy.detach()}


class AdversarialTask(RangeTask):
    """Stage 3: trains `dslr.trainable` (the dynamic encoder, or the inpainting translator of the `inpaint`
    architecture); the autoencoder and discriminator stay frozen. `params` is the `dslr` section, `ranges` the
    `range_images` section (SLAM branch, augmentation, reconstruction loss), `slam` the shared `slam` section."""

    def __init__(self, dslr: DSLR | InpaintingDSLR, data: RangeSequences, params: DSLRParams,
                 ranges: RangeImageParams, slam: SlamParams):
        self.dslr = dslr
        self.adversarial_weight = params.adversarial_weight
        self.arch = params.model
        self.mask_tolerance = params.model.mask_tolerance_m / data.layout.scale_m
        self.bce = nn.BCEWithLogitsLoss()
        self._code: torch.Tensor | None = None
        self._heads: tuple[torch.Tensor, torch.Tensor, torch.Tensor | None] | None = None
        device = next(dslr.parameters()).device
        self.mask_pos_weight = mask_pos_weight(self.arch, data, self.mask_tolerance)
        self.mask_bce = nn.BCEWithLogitsLoss(pos_weight=torch.tensor(self.mask_pos_weight, device=device))
        super().__init__(dslr.trainable, self._translate, data.dynamic.to(device), data.static.to(device),
                         data, params.training.batch_size, ranges.slam, branch_slam_params(slam, ranges.slam),
                         ranges.augment, ranges.reconstruction_loss)

    def _translate(self, dynamic: torch.Tensor) -> torch.Tensor:
        if isinstance(self.dslr, InpaintingDSLR):
            decoded, logits, validity = self.dslr.translator(dynamic)
            self._heads = (decoded, logits, validity)
            out = compose(dynamic, decoded, logits)
            return out if validity is None else drop_invalid(out, validity)
        self._code = self.dslr.dynamic_encoder(dynamic)
        return self.dslr.autoencoder.decode(self._code)

    def extra_model_losses(self, inputs: torch.Tensor, targets: torch.Tensor, pred: torch.Tensor,
                           frames: torch.Tensor) -> dict:
        with torch.no_grad():
            partner = self.dslr.autoencoder.encode(self.targets[frames.roll(1)])
        if self._heads is None:
            logits = self.dslr.discriminator(partner, self._code)
            return {"adversarial": self.adversarial_weight * self.bce(logits, torch.ones_like(logits))}
        decoded, mask_logits, validity = self._heads
        logits = self.dslr.discriminator(partner, self.dslr.autoencoder.encode(pred))
        mask = dynamic_mask_target(inputs, targets, self.mask_tolerance)
        terms = {"adversarial": self.adversarial_weight * self.bce(logits, torch.ones_like(logits)),
                 "inpaint": self.arch.inpaint_weight * reconstruction_loss(decoded, targets, self.reconstruction),
                 "mask": self.arch.mask_weight * self.mask_bce(mask_logits, mask)}
        if validity is not None:
            returns = (targets[:, :1] > 0).to(validity.dtype)
            terms["validity"] = self.arch.mask_weight * self.bce(validity, returns)
        return terms


def mask_pos_weight(arch: DSLRModelParams, data: RangeSequences, tolerance: float) -> float:
    """The mask head's BCE weight of a dynamic pixel: `arch.mask_pos_weight`, with `arch.mask_balance` times
    the static-to-dynamic ratio of the mask targets over all training pairs of `data` (tolerance in the
    images' normalised units). A set whose pixels are 74 % dynamic (ARD-16) then gets 0.35 x the weight of
    a balanced one and a set with 36 % (CARLA-64) 1.78 x: without it a weight chosen for CARLA-64 drove the
    ARD-16 mask head to call every pixel dynamic."""
    if not arch.mask_balance:
        return arch.mask_pos_weight
    share = float(dynamic_mask_target(data.dynamic, data.static, tolerance).mean())
    share = min(max(share, 1e-3), 1 - 1e-3)  # a set without (or of only) dynamic pixels: a finite weight
    return arch.mask_pos_weight * (1 - share) / share


def _freeze(module: nn.Module) -> None:
    module.eval()
    for p in module.parameters():
        p.requires_grad_(False)


def _meta(data: RangeSequences, dataset: str, model: ModelParams, discriminator: DiscriminatorParams) -> dict:
    height, width = data.dynamic.shape[-2:]
    return {"dataset": dataset, "height": int(height), "width": int(width), "scale_m": data.layout.scale_m,
            "model": model.model_dump(), "discriminator": discriminator.model_dump()}


def paper_params(dslr: DSLRParams) -> DSLRParams:
    """The `dslr` section with stage 3's translator set to the paper's architecture (`dslr.model.arch: paper`):
    the `dslr_paper` runs that show the paper's floor beside the default translator's."""
    return dslr.model_copy(update={"model": dslr.model.model_copy(update={"arch": "paper"})})


def build_dslr(meta: dict) -> DSLR | InpaintingDSLR:
    """An untrained DSLR of the architecture and sizes stored in a run's metadata (runs written before the
    `inpaint` architecture existed hold no `translator` entry and are the paper's)."""
    model = ModelParams(**meta["model"])
    ae = RangeAutoencoder(meta["height"], meta["width"], model)
    discriminator = PairDiscriminator(model.latent, DiscriminatorParams(**meta["discriminator"]))
    if DSLRModelParams(**meta.get("translator", {"arch": "paper"})).arch == "paper":
        return DSLR(ae, discriminator)
    translator = DSLRModelParams(**meta["translator"])
    widths = model.model_copy(update={"base_channels": translator.base_channels or model.base_channels})
    return InpaintingDSLR(ae, discriminator, MaskedInpainter(meta["height"], meta["width"], widths,
                                                             validity=translator.validity_head,
                                                             residual=translator.residual,
                                                             fill=translator.fill))


def pretrain(dslr: DSLRParams, ranges: RangeImageParams, slam: SlamParams, runtime: RuntimeParams, root: str | Path,
             dataset: str, seed: int, out: str | Path, curves_path: str | Path, resume: bool = False,
             timings_path: str | Path | None = None) -> Path:
    """Stages 1 and 2 for `dataset` and `seed` into the run folder `out` (`autoencoder/`, `discriminator/`);
    their curves beside `curves_path` as `<stem>_autoencoder.csv` and `<stem>_discriminator.csv` (wall times
    likewise beside `timings_path`). The sections are `dslr`, `range_images` (preprocessing, model, SLAM
    branch), `slam`, `runtime` (the device); `root` is `data.root`."""
    device = resolve_device(runtime)
    data = load_dslr_training(dslr, ranges.preprocess, root, dataset)
    meta = _meta(data, dataset, ranges.model, dslr.discriminator)
    seed_everything(seed)
    model = build_dslr(meta).to(device)
    out, curves = Path(out), Path(curves_path)
    dynamic, static = data.dynamic.to(device), data.static.to(device)
    both = torch.cat((dynamic, static))
    stage1 = RangeTask(model.autoencoder, model.autoencoder, both, both, data,
                       dslr.autoencoder.batch_size, ranges.slam, branch_slam_params(slam, ranges.slam),
                       ranges.augment, ranges.reconstruction_loss)
    fit(stage1, dslr.autoencoder.schedule(), out / "autoencoder", seed=seed, use_slam=False, resume=resume,
        curves_path=curves.with_name(f"{curves.stem}_autoencoder.csv"),
        timings_path=_beside(timings_path, "autoencoder"), meta=meta,
        desc=f"dslr {dataset} seed{seed} autoencoder")
    _freeze(model.autoencoder)
    stage2 = DiscriminatorTask(model.discriminator, model.autoencoder, dynamic, static,
                               dslr.pair_discriminator.batch_size)
    fit(stage2, dslr.pair_discriminator.schedule(), out / "discriminator", seed=seed, use_slam=False,
        resume=resume, curves_path=curves.with_name(f"{curves.stem}_discriminator.csv"),
        timings_path=_beside(timings_path, "discriminator"), meta=meta,
        desc=f"dslr {dataset} seed{seed} discriminator")
    return out


def _beside(path: str | Path | None, stage: str) -> Path | None:
    """`<stem>_<stage>.csv` beside `path` (a pretraining stage's own file), or None without a path."""
    return None if path is None else Path(path).with_name(f"{Path(path).stem}_{stage}.csv")


def build_adversarial_task(dslr: DSLRParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path,
                           dataset: str, device: torch.device,
                           pretrained: Path | None = None) -> tuple[AdversarialTask, DSLR, dict]:
    """Stage 3's task on `device`: from the stages 1-2 run folder `pretrained`, or (for timing only, with
    `pretrained=None`) from a freshly initialised autoencoder and discriminator. The sections are `pretrain`'s
    but `runtime`."""
    data = load_dslr_training(dslr, ranges.preprocess, root, dataset)
    meta = _meta(data, dataset, ranges.model, dslr.discriminator)
    if pretrained is not None:
        ae_state, meta = load_model_state(pretrained / "autoencoder", device)
        disc_state, _ = load_model_state(pretrained / "discriminator", device)
        if abs(data.layout.scale_m - meta["scale_m"]) > 1e-6 * meta["scale_m"]:
            raise DataError(f"{pretrained}: pretrained on data with scale {meta['scale_m']}, now "
                            f"{data.layout.scale_m}: re-run the pretrain stage")
    meta = {**meta, "translator": dslr.model.model_dump()}  # stage 3's, not a stages 1-2 setting
    model = build_dslr(meta).to(device)
    if pretrained is not None:
        load_weights(model.autoencoder, ae_state, pretrained / "autoencoder")
        load_weights(model.discriminator, disc_state, pretrained / "discriminator")
    model.start_adversarial()
    _freeze(model.autoencoder)
    _freeze(model.discriminator)
    return AdversarialTask(model, data, dslr, ranges, slam), model, meta


def adversarial_steps(dslr: DSLRParams, ranges: RangeImageParams, slam: SlamParams, root: str | Path, dataset: str,
                      pretrained: str | Path, validation: Callable | None = None) -> ModelSteps:
    """Stage 3's part of the experiment flow (`diffslam.experiments.common.flow`) on `dataset` from the stages
    1-2 run folder `pretrained`: the task of `build_adversarial_task`, and the whole model saved as `dslr.pt`
    after `fit`; `validation` is the gamma sweep's metric builder (`diffslam.experiments.dslr.gamma`), None for
    the training runs. The sections are `pretrain`'s but `runtime`."""

    def task_and_meta(device: torch.device) -> tuple[AdversarialTask, dict]:
        task, _, meta = build_adversarial_task(dslr, ranges, slam, root, dataset, device, Path(pretrained))
        return task, meta

    def save_translator(task: AdversarialTask, meta: dict, out: Path, variant: str, seed: int) -> None:
        checkpoint.save({"state_dict": task.dslr.state_dict(), "meta": {**meta, "variant": variant, "seed": seed}},
                        out / TRANSLATOR)

    return ModelSteps(name="dslr", label=f"dslr {dataset}", training=dslr.training, build_task=task_and_meta,
                      references=REFERENCES_FILE, validation=validation, metric_name="chamfer",
                      after_fit=save_translator)


def train_adversarial(dslr: DSLRParams, ranges: RangeImageParams, slam: SlamParams, runtime: RuntimeParams,
                      root: str | Path, dataset: str, variant: str, seed: int, pretrained: str | Path,
                      out: str | Path, curves_path: str | Path, resume: bool = False,
                      gamma_path: str | Path = GAMMA_FILE, timings_path: str | Path | None = None) -> Path:
    """Stage 3 (`variant` baseline or slam) from the stages 1-2 run folder `pretrained` into the run folder
    `out` (`flow.train_run`), which also gets `dslr.pt` (the whole model); its curves to `curves_path` (wall
    times to `timings_path`). The sections are `pretrain`'s; the SLAM variant reads `gamma: auto` from
    `gamma_path` (the gamma-selection stage's file, `diffslam.experiments.dslr.gamma`)."""
    return train_run(adversarial_steps(dslr, ranges, slam, root, dataset, pretrained), runtime, variant, seed, out,
                     curves_path=curves_path, timings_path=timings_path, resume=resume, gamma_path=gamma_path).out_dir


def load_translator(folder: str | Path, device: torch.device) -> tuple[DSLR | InpaintingDSLR, dict]:
    """A trained DSLR (eval mode) from a stage-3 run folder, and its metadata."""
    obj = checkpoint.load(Path(folder) / TRANSLATOR, device)
    checkpoint.require_meta(obj.get("meta") if isinstance(obj.get("meta"), dict) else {},
                            ("height", "width", "scale_m", "model", "discriminator"), Path(folder) / TRANSLATOR, "DSLR")
    model = build_dslr(obj["meta"]).to(device)
    load_weights(model, obj["state_dict"], Path(folder) / TRANSLATOR)
    return model.eval(), obj["meta"]
