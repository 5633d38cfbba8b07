"""Parameters of DSLR (Kumar et al., AAAI 2021): its three training stages, and navigation on its translations.

Stage 1 (`autoencoder`) trains the autoencoder on static and dynamic scans, stage 2 (`discriminator`) the pair
discriminator on its latents, stage 3 (`training`, the adversarial stage) the dynamic-scan encoder; the SLAM
loss enters only there (warm-up, every k-th epoch, gamma), so stages 1-2 have no SLAM fields. The autoencoder's
sizes, the preprocessing and the SLAM branch are the shared `range_images` section. The paper: 50 adversarial
epochs, warm-up 15, k = 5 (7 SLAM epochs), latent 160, 64 base channels.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from diffslam.config.base import Section
from diffslam.config.training import OptimiserParams, PretrainingParams, TrainingParams, require_slam_epoch
from diffslam.experiments.range_images.config import adam
from diffslam.models.params import DiscriminatorParams


class DSLRModelParams(Section):
    """Stage 3's translator. `paper`: DSLR's dynamic encoder into the autoencoder's frozen decoder (every output
    pixel decoded from the bottleneck code). `inpaint`: a U-Net with a dynamic-mask head and an inpainting head
    whose output keeps the input where the mask says static (`diffslam.models.inpainting`), trained on the pairs:
    the reconstruction loss of the composed output, `inpaint_weight` x that of the inpainting head's full image,
    `mask_weight` x the mask head's BCE against the pixels where the pair differs by more than
    `mask_tolerance_m`, and the adversarial loss on the frozen encoder's code of the composed output."""

    arch: Literal["paper", "inpaint"] = Field("inpaint", description="paper (DSLR's encoder -> frozen decoder) | "
                                              "inpaint (U-Net with a dynamic-mask head)")
    mask_tolerance_m: float = Field(0.5, gt=0, description="a pixel is dynamic (the mask's target) where the scans "
                                    "differ by more, metres, in d or z")
    mask_weight: float = Field(1.0, ge=0, description="weight of the mask head's BCE")
    mask_pos_weight: float = Field(2.0, gt=0, description="BCE weight of a dynamic pixel against a static one "
                                   "(x the static/dynamic ratio with mask_balance)")
    mask_balance: bool = Field(True, description="scale mask_pos_weight by the training pairs' static/dynamic "
                               "pixel ratio")
    inpaint_weight: float = Field(1.0, ge=0, description="weight of the inpainting head's reconstruction loss over "
                                  "the whole image")
    base_channels: int | None = Field(8, ge=1, description="the U-Net's full-resolution channels, doubled per stage "
                                      "(null: range_images.model's)")
    fill: Literal["chord", "nearest"] = Field("chord", description="the masked pixels' starting guess: chord "
                                              "between the row's static returns | nearest")
    residual: bool = Field(False, description="a learned residual on the row fill of the masked pixels (false: "
                           "the network learns the mask)")
    validity_head: bool = Field(False, description="a ray-drop head: pixels it calls no-return leave the output's "
                                "point cloud")


class DufomapParams(Section):
    """DUFOMap's three settings (the names of its paper and package; defaults: its KITTI configuration)."""

    resolution_m: float = Field(0.1, gt=0, description="voxel edge of its free/occupied map")
    inflate_hits_m: float = Field(0.2, ge=0, description="d_s: distance around hits kept occupied")
    inflate_unknown: int = Field(1, ge=0, description="d_p: voxels of unknown space inflated")


class VisibilityParams(Section):
    """The range-image visibility check: a point is dynamic where neighbour frames see through it.

    That is where `min_votes` of the frames within `neighbours` of its own see more than `margin_m` +
    `margin_rel` x its range beyond it along its ray."""

    neighbours: int = Field(3, ge=1, description="frames on either side that vote")
    margin_m: float = Field(0.5, ge=0, description="fixed part of the see-through margin, metres")
    margin_rel: float = Field(0.02, ge=0, description="part of the margin proportional to the point's range")
    min_votes: int = Field(1, ge=1, description="frames that must see through the point")


class RemovalParams(Section):
    """The dynamic-removal references of Tables 2, A1 and 3 (`diffslam.experiments.dslr.removal`)."""

    dufomap: DufomapParams = Field(DufomapParams(), description="DUFOMap's KITTI settings")
    visibility: VisibilityParams = VisibilityParams()


def _stage(epochs: int, optimiser: OptimiserParams | None = None) -> PretrainingParams:
    """A stage without the SLAM loss (stages 1 and 2); Adam 1e-3 without decay unless `optimiser` is given."""
    return PretrainingParams(epochs=epochs, batch_size=8, optimiser=optimiser or adam())


class DSLRParams(Section):
    """DSLR's three training stages (autoencoder, pair discriminator, adversarial translator)."""

    datasets: list[str] = Field(default_factory=lambda: ["carla64", "ard16"],
                                 description="sets trained and tested; add kitti (tests on 08, the paper)")
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2], description="one run per seed and variant")
    max_train_frames: int = Field(256, ge=1, description="frames in all, the first ones of each training sequence "
                                  "(contiguous)")
    max_eval_frames: int = Field(16, ge=1, description="first frames of each test run for the Chamfer distance")
    adversarial_weight: float = Field(0.01, ge=0, description="weight of the adversarial BCE beside the "
                                      "reconstruction loss to the static scan")
    model: DSLRModelParams = Field(DSLRModelParams(), description="stage 3's translator")
    removal: RemovalParams = Field(RemovalParams(), description="the dynamic-removal references of Tables 2, A1, 3 "
                                   "(KISS-ICP's poses on the dynamic scans)")
    discriminator: DiscriminatorParams = DiscriminatorParams()
    autoencoder: PretrainingParams = Field(
        _stage(48, adam(0.002).model_copy(update={"lr_step_epochs": 16, "lr_decay": 0.4})),
        description="stage 1, the autoencoder on static and dynamic scans (no SLAM loss)")
    pair_discriminator: PretrainingParams = Field(_stage(10), description="stage 2, the pair discriminator on the "
                                                  "latents (no SLAM loss)")
    training: TrainingParams = Field(
        TrainingParams(epochs=9, warmup_epochs=2, slam_every=2, gamma="auto", batch_size=8,
                       optimiser=adam(0.002).model_copy(update={"lr_step_epochs": 4, "lr_decay": 0.5})),
        description="stage 3, adversarial, with the SLAM loss (the paper: 50 epochs, warm-up 15, k 5)")

    _slam_epoch = field_validator("training")(require_slam_epoch)


class FrameIcpParams(Section):
    """The primary odometry: frame-to-frame point-to-plane ICP (Open3D), scan t onto t-1.

    Table 3's; `diffslam.experiments.dslr.frame_icp`."""

    min_range_m: float = Field(2.0, ge=0, description="points nearer the sensor than this are dropped")
    max_range_m: float = Field(80.0, gt=0, description="points farther than this are dropped")
    voxel_size_m: float = Field(0.5, gt=0, description="voxel of the downsampling of both clouds")
    max_correspondence_m: float = Field(1.0, gt=0, description="the gate: pairs farther apart are rejected")
    normal_radius_m: float = Field(2.0, gt=0, description="the target normals' neighbourhood radius")
    normal_neighbours: int = Field(20, ge=3, description="the target normals' most neighbours")
    max_iterations: int = Field(30, ge=1, description="ICP iterations a pair")
    constant_velocity: bool = Field(True, description="start each pair from the previous step's motion")

    @model_validator(mode="after")
    def _range_window(self) -> FrameIcpParams:
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m {self.min_range_m:g} must be below max_range_m {self.max_range_m:g}")
        return self


class KissIcpParams(Section):
    """The second odometry: KISS-ICP, a robust local-map odometry.

    Table 3's; KISS-ICP: Vizzo et al., RA-L 2023 (`diffslam.experiments.dslr.kiss_icp`)."""

    max_range_m: float = Field(80.0, gt=0, description="points farther than this are dropped")
    min_range_m: float = Field(2.0, ge=0, description="points nearer than this are dropped")
    voxel_size_m: float = Field(1.0, gt=0, description="KISS-ICP map voxel; its default is max_range / 100")
    max_points_per_voxel: int = Field(20, ge=1, description="points a map voxel holds at most")
    initial_threshold_m: float = Field(2.0, gt=0, description="the adaptive correspondence threshold's start")
    min_motion_th_m: float = Field(0.1, ge=0, description="smallest motion that updates the adaptive threshold")


class NavigationParams(Section):
    """Two odometries on DSLR's translations of each SLAM run (Table 3).

    Independent odometries (not the differentiable one used in training) on the metric clouds of DSLR's
    translations, the raw dynamic and the true static scans: the primary frame-to-frame ICP (`frame_icp`) and
    KISS-ICP (`kiss_icp`)."""

    runs: dict[str, list[str]] = Field(
        default_factory=lambda: {"carla64": ["0", "1", "2", "3"], "ard16": ["3"]},
        description="SLAM runs per dataset",
    )
    max_frames: int = Field(80, ge=2, description="frames of each run given to the odometries (the first ones)")
    frame_icp: FrameIcpParams = FrameIcpParams()
    kiss_icp: KissIcpParams = KissIcpParams()
    removal_poses: Literal["kiss_icp", "frame_icp"] = Field(
        "kiss_icp", description="whose poses on the dynamic scans the removal references (DUFOMap, visibility) use")
    rpe_delta: int = Field(1, ge=1, description="RPE pair spacing in frames")
    align: str = Field("se3", pattern="^(se3|sim3|origin|none)$", description="trajectory alignment before ATE")
