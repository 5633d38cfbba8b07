"""Parameters of the benchmark (the prepare stage): sensors, the synthetic world, the three sets and their splits.

Each set (`carla64`, `ard16`, `kitti`) is either simulated (`source: synthetic`, the default) or imported from
real data in its published format (`kitti`: SemanticKITTI sequences, `dslr`: DSLR's `s{i}.npy`/`d{i}.npy`
blocks, `gndnet`: GndNet's processed npy). Either way `diffslam prepare` writes it to `root/<set>/` in one format.
"""

from __future__ import annotations

import re
from typing import Any

from pydantic import Field, ValidationError, field_validator, model_validator

from diffslam.config.base import Section
from diffslam.config.bounds import (
    MAX_PIXELS,
    MAX_RANGE_M,
    MAX_SEQUENCE_BYTES,
    gib,
    grid_cells,
    interval,
    ordered,
    sequence_bytes,
)


class SensorParams(Section):
    """A spinning LiDAR: `beams` rows equally spaced from `fov_up_deg` to `fov_down_deg`, `width` columns."""

    beams: int = Field(64, ge=1, description="rows of the range image, one per laser")
    fov_up_deg: float = Field(2.0, ge=-90, le=90, description="elevation of the top beam, degrees")
    fov_down_deg: float = Field(-24.8, ge=-90, le=90, description="elevation of the bottom beam, degrees")
    width: int = Field(512, ge=8, description="columns of the range image (azimuth steps of a sweep)")
    max_range: float = Field(80.0, gt=0, le=MAX_RANGE_M, description="farthest return, metres")
    min_range: float = Field(1.0, ge=0, description="nearest return, metres")
    height: float = Field(1.73, ge=0, description="mounting height above the ground under the vehicle, metres")
    range_noise_std: float = Field(0.02, ge=0, description="Gaussian range noise, metres")
    dropout: float = Field(0.02, ge=0, lt=1, description="probability that a return is lost")

    @model_validator(mode="after")
    def _fov_order(self) -> SensorParams:
        if self.fov_up_deg <= self.fov_down_deg:
            raise ValueError("fov_up_deg must be above fov_down_deg")
        ordered(self.min_range, self.max_range, "min_range", "max_range")  # else no return at all
        if self.beams * self.width > MAX_PIXELS:
            raise ValueError(f"beams x width = {self.beams} x {self.width} = {self.beams * self.width} pixels per "
                             f"sweep, more than the maximum of {MAX_PIXELS}")
        return self


class GridParams(Section):
    """GndNet's bird's-eye grid over x, y in the sensor frame (metres)."""

    x_min: float = Field(-50.0, description="rear edge, metres")
    x_max: float = Field(50.0, description="front edge, metres")
    y_min: float = Field(-50.0, description="right edge, metres")
    y_max: float = Field(50.0, description="left edge, metres")
    cell: float = Field(1.0, gt=0, description="cell edge, metres")

    @model_validator(mode="after")
    def _not_empty(self) -> GridParams:
        grid_cells(self.x_min, self.x_max, self.y_min, self.y_max, self.cell)
        return self

    @property
    def cells(self) -> int:
        """Cells of the grid (nx * ny)."""
        return grid_cells(self.x_min, self.x_max, self.y_min, self.y_max, self.cell)


class TerrainParams(Section):
    """The height field: a few swells plus short bumps, all smooth sinusoids.

    The swells are hills: crests and sags within the sensor's 20 m. The road's cross-section is added on top
    (`RoadsideParams`)."""

    hills: int = Field(4, ge=0, description="number of long sinusoids")
    hill_wavelength_m: tuple[float, float] = Field((30.0, 120.0), description="range of the hills' wavelengths")
    max_slope: float = Field(0.12, ge=0, description="bound on the summed hill slopes (rise over run)")
    bumps: int = Field(4, ge=0, description="number of short sinusoids")
    bump_wavelength_m: tuple[float, float] = Field((6.0, 20.0), description="range of the bumps' wavelengths")
    bump_amplitude_m: float = Field(0.05, ge=0, description="amplitude of each bump")

    @field_validator("hill_wavelength_m", "bump_wavelength_m")
    @classmethod
    def _wavelengths(cls, value: tuple[float, float], info) -> tuple[float, float]:
        return interval(value, positive=True)


class RoadsideParams(Section):
    """The road's cross-section (`diffslam.data.sim.roadside`): camber, curbs, driveways, ditches and banks."""

    camber: float = Field(0.02, ge=0, description="cross fall of the lanes from the crown, rise over run")
    curb_height_m: tuple[float, float] = Field((0.1, 0.2), description="range of the curbs' heights")
    driveways_per_100m: float = Field(2.0, ge=0, description="per side: curb lowered to the road, with ramps")
    ditch_depth_m: float = Field(0.5, ge=0, description="deepest ditch behind the sidewalk")
    bank_height_m: float = Field(2.5, ge=0, description="highest cutting / deepest embankment beside the road")
    bank_slope: float = Field(0.33, gt=0, description="rise over run of a bank")
    bank_wavelength_m: tuple[float, float] = Field((60.0, 200.0), description="range of the banks' wavelengths "
                                                   "along the road")

    @field_validator("curb_height_m", "bank_wavelength_m")
    @classmethod
    def _ranges(cls, value: tuple[float, float], info) -> tuple[float, float]:
        return interval(value, positive=info.field_name == "bank_wavelength_m")


class SceneParams(Section):
    """Density of the static scene along the road and of the dynamic actors (per 100 m of road)."""

    road_half_width: float = Field(7.0, gt=0, description="metres, centreline to curb (7: two 3.5 m lanes per "
                                   "direction)")
    sidewalk_width: float = Field(3.0, ge=0, description="metres, curb to building line")
    buildings_per_100m: float = Field(9.0, ge=0, description="per side of the road")
    building_gap_prob: float = Field(0.5, ge=0, le=1, description="share of building slots left open or walled")
    poles_per_100m: float = Field(5.0, ge=0, description="per side")
    trees_per_100m: float = Field(5.0, ge=0, description="per side")
    parked_cars_per_100m: float = Field(3.0, ge=0, description="per side")
    moving_cars_per_100m: float = Field(3.0, ge=0, description="per direction")
    pedestrians_per_100m: float = Field(6.0, ge=0, description="on the sidewalks, both sides")
    lead_car: bool = Field(True, description="a vehicle ahead of and one behind the ego vehicle in its lane")
    lanes_per_side: int = Field(2, ge=1, description="driving lanes per direction, each road_half_width / "
                                "lanes_per_side wide")
    ego_lane: int = Field(0, ge=0, description="the lane of the right side the ego drives, 0 the innermost")
    platoon_vehicles: int = Field(4, ge=0, description="per same-direction lane beside the ego's: drive with it, "
                                  "the nearest 3-15 m away")
    truck_share: float = Field(0.4, ge=0, le=1, description="of the moving vehicles: trucks and buses (7-12 m long, "
                               "3-3.8 m tall)")
    parked_cars_dynamic: bool = Field(True, description="movable, so dynamic (DSLR's convention): absent from the "
                                      "static scans")
    open_stretch_share: float = Field(0.5, ge=0, lt=1, description="of the road, open land: no buildings, walls or "
                                      "parked cars (trees, poles, bushes remain)")
    bushes_per_100m: float = Field(30.0, ge=0, description="per side, on the open stretches only")
    open_tree_share: float = Field(1.0, ge=0, le=1, description="share of the trees kept on the open stretches")
    lead_gap_m: tuple[float, float] = Field((4.0, 12.0), description="bumper-to-bumper gap to the vehicles ahead "
                                            "and behind, metres (a queue)")

    @field_validator("lead_gap_m")
    @classmethod
    def _gap(cls, value: tuple[float, float]) -> tuple[float, float]:
        return interval(value)


class EgoParams(Section):
    """The ego vehicle's drive: speed varies smoothly, the road turns, the driver slows for bends."""

    speed_range: tuple[float, float] = Field((6.0, 12.0), description="range of the ego's speed, m/s")
    turns_per_100m: float = Field(1.0, ge=0, description="along the driven part of the road")
    max_turn_deg: float = Field(90.0, ge=0, description="largest heading change of one turn, degrees")
    min_turn_radius_m: float = Field(12.0, gt=0, description="tightest bend of the road's centreline")
    max_lateral_accel: float = Field(3.0, gt=0, description="m/s^2; the ego slows for bends to stay within it")
    rate_hz: float = Field(10.0, gt=0, description="sweeps per second; consecutive frames are consecutive sweeps")

    @field_validator("speed_range")
    @classmethod
    def _speeds(cls, value: tuple[float, float]) -> tuple[float, float]:
        return interval(value)


SEQUENCE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")
"""A sequence name: a plain file name (its `.npz` lies in the set's folder), never a path or a hidden file."""


class SetParams(Section):
    """One set: its sensor, its splits (split name -> sequence names) and frames per sequence of each split.

    `source`/`path` point it at real data instead of the simulator (`split_paths` overrides `path` per split,
    e.g. DSLR's SLAM runs lie in their own folder). `frames` caps the frames imported from real data (0 = all).
    """

    source: str = Field("synthetic", pattern=r"^[a-z][a-z0-9_]*$",
                        description="synthetic (the simulator) or a format of diffslam.data.formats (real data)")
    path: str = Field("", description="folder of the real data (not synthetic)")
    split_paths: dict[str, str] = Field({}, description="split -> its own folder, over `path`")
    sensor: SensorParams = SensorParams()
    scene: dict[str, Any] = Field(default_factory=dict, description="keys of `data.scene` this set's worlds "
                                  "change")
    splits: dict[str, list[str]] = Field(description="split -> its sequence names")
    frames: dict[str, int] = Field(description="split -> frames per sequence (real data: at most; 0 = all)")

    @model_validator(mode="after")
    def _frames_per_split(self) -> SetParams:
        missing = sorted(set(self.splits) - set(self.frames))
        if missing:
            raise ValueError(f"frames: no frame count for split(s) {missing}")
        if self.source != "synthetic" and not self.path and not self.split_paths:
            raise ValueError(f"source '{self.source}' needs a path")
        bad = sorted(k for k, v in self.frames.items() if v < 0 or (v == 0 and self.source == "synthetic"))
        if bad:
            raise ValueError(f"frames: split(s) {bad} need a positive frame count (0 = all, for real data only)")
        owner: dict[str, str] = {}
        for split, names in self.splits.items():
            for name in names:
                if not SEQUENCE_NAME.fullmatch(name):
                    raise ValueError(f"splits.{split}: sequence name {name!r} is not a plain name (letters, digits, "
                                     f"'_', '-', '.'; not starting with '.'): it names a file under the set's folder")
                if owner.setdefault(name, split) != split:
                    raise ValueError(f"splits: sequence '{name}' is in both '{owner[name]}' and '{split}' (the splits "
                                     f"of a set must be disjoint, or a model is tested on its training data)")
        return self




def _names(first: int, last: int, digits: int = 2) -> list[str]:
    return [f"{i:0{digits}d}" for i in range(first, last + 1)]


class DataParams(Section):
    """The benchmark: where it lives and how each set is made (the prepare stage)."""

    root: str = Field("data/benchmark", description="folder of the prepared sets")
    seed: int = Field(0, ge=0, description="seed of the simulated worlds (non-negative)")
    grid: GridParams = GridParams()
    terrain: TerrainParams = TerrainParams()
    roadside: RoadsideParams = RoadsideParams()
    scene: SceneParams = SceneParams()
    ego: EgoParams = EgoParams()
    carla64: SetParams = Field(SetParams(
        splits={"train": _names(0, 7) + _names(15, 22), "val": ["08"], "test": _names(9, 14),
                "slam": ["0", "1", "2", "3"]},
        frames={"train": 20, "val": 40, "test": 40, "slam": 300},
    ), description="CARLA-64's stand-in: 64 beams; training in 16 blocks of 20 frames (more scenes, same frames)")
    ard16: SetParams = Field(SetParams(
        sensor=SensorParams(beams=16, fov_up_deg=15.0, fov_down_deg=-15.0, width=1024, max_range=100.0,
                            range_noise_std=0.03),
        scene={"lanes_per_side": 3, "ego_lane": 1, "road_half_width": 10.5, "truck_share": 0.7},
        splits={"train": ["0", "1", "2"], "test": ["3"]},
        frames={"train": 60, "test": 300},
    ), description="ARD-16's: an industrial site, a wider road, the ego in the middle lane, mostly trucks")
    kitti: SetParams = Field(SetParams(
        scene={"platoon_vehicles": 0, "lead_car": False},
        splits={"train": ["00", "02", "03", "04", "06", "08", "10"], "test": ["01", "05", "07", "09"]},
        frames={"train": 40, "test": 40},
    ), description="SemanticKITTI's stand-in: streets where odometry tracks (no traffic driving with the ego)")

    @model_validator(mode="before")
    @classmethod
    def _complete_sets(cls, values: object) -> object:
        """A set given in part (e.g. `kitti: {source: kitti, path: ...}`) keeps its defaults for the keys it
        leaves out, its sensor too; `splits` and `frames`, when given, replace the defaults whole."""
        if not isinstance(values, dict):
            return values
        values = dict(values)
        for name in SET_NAMES:
            given = values.get(name)
            if isinstance(given, dict):
                default = cls.model_fields[name].default.model_dump()
                sensor = given.get("sensor")
                merged = {**default, **given}
                if isinstance(sensor, dict):
                    merged["sensor"] = {**default["sensor"], **sensor}
                values[name] = merged
        return values

    @model_validator(mode="after")
    def _set_scenes(self) -> DataParams:
        for name in SET_NAMES:
            self.scene_of(name)
            self._check_size(name)
        return self

    def _check_size(self, name: str) -> None:
        """`ValueError` naming the keys when one simulated sequence of set `name` would not fit in memory."""
        sp = self.set_params(name)
        if sp.source != "synthetic" or not sp.frames:
            return
        split, frames = max(sp.frames.items(), key=lambda item: item[1])
        drive_m = frames * self.ego.speed_range[1] / self.ego.rate_hz
        size = sequence_bytes(frames, sp.sensor.beams * sp.sensor.width, self.grid.cells, drive_m,
                              sp.sensor.max_range)
        if size > MAX_SEQUENCE_BYTES:
            raise ValueError(
                f"{name}: a sequence of split '{split}' would hold about {gib(size)} while it is built, more than "
                f"{gib(MAX_SEQUENCE_BYTES)} ({name}.frames.{split} {frames} x {name}.sensor.beams x width "
                f"{sp.sensor.beams} x {sp.sensor.width}, grid {self.grid.cells} cells, a drive of {drive_m:.3g} m "
                f"(frames x ego.speed_range's high end / ego.rate_hz) within {name}.sensor.max_range "
                f"{sp.sensor.max_range:g} m)")

    def set_params(self, name: str) -> SetParams:
        """The parameters of set `name` (one of carla64, ard16, kitti)."""
        return getattr(self, name)

    def scene_of(self, name: str) -> SceneParams:
        """The scene of set `name`'s worlds: `data.scene` with the set's own `scene` keys over it."""
        overrides = self.set_params(name).scene
        unknown = sorted(set(overrides) - set(SceneParams.model_fields))
        if unknown:
            raise ValueError(f"{name}.scene: unknown key(s) {unknown}; known: {sorted(SceneParams.model_fields)}")
        try:
            return SceneParams.model_validate({**self.scene.model_dump(), **overrides})
        except ValidationError as err:
            problems = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in err.errors())
            raise ValueError(f"{name}.scene: {problems}") from None


SET_NAMES: tuple[str, ...] = tuple(name for name, field in DataParams.model_fields.items()
                                   if field.annotation is SetParams)
"""The benchmark's sets, the `SetParams` fields of `DataParams`, in the order `prepare` builds them: a new set is
one new field (docs/extending.md)."""
