"""The benchmark's ground is a real problem: the road's cross-section (camber, curbs, sidewalks, driveway ramps,
ditches, banks) and short crests and sags make it no plane in the sensor frame, while it stays a smooth
surface that the returns sample; the drive slows for bends."""

import numpy as np

from diffslam.config.data import DataParams, EgoParams, SensorParams
from diffslam.data.frame import GROUND
from diffslam.data.grid import GridSpec
from diffslam.data.sim.road import STEP_M, Road
from diffslam.data.sim.roadside import DITCH_WIDTH_M, PARKING_M, RAMP_M, Roadside
from diffslam.data.sim.world import build_world, simulate_sequence
from diffslam.data.stats import elevation_figures, trajectory_figures

DATA = DataParams()


def straight_roadside(seed: int = 0) -> Roadside:
    road = Road.random(-200, 200, EgoParams(turns_per_100m=0.0), np.random.default_rng(seed))
    return Roadside.random(road, DATA.scene, DATA.roadside, np.random.default_rng(seed))


def at(roadside: Roadside, s: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Cross-section offsets (m) at arc lengths `s` and lateral offsets `d` of a straight road."""
    xy, _ = roadside.road.pose2d(s, d)
    ss, dd = roadside.frame(xy)
    np.testing.assert_allclose(dd, d, atol=1e-6)
    return roadside.near(ss, dd)


def test_camber_curb_and_sidewalk():
    side = straight_roadside()
    w, p = DATA.scene.road_half_width, DATA.roadside
    s = np.linspace(-150, 150, 3000)
    crown, edge = at(side, s, np.zeros_like(s)), at(side, s, np.full_like(s, -(w + PARKING_M) + 0.01))
    np.testing.assert_allclose(crown - edge, p.camber * (w + PARKING_M - 0.01), atol=1e-9)
    walk = at(side, s, np.full_like(s, -(w + PARKING_M) - 0.2)) - edge
    curb = walk.max()
    assert p.curb_height_m[0] <= curb <= p.curb_height_m[1] + 0.01
    # most of the kerb stands at the curb height; driveways lower it to the road, over ramps
    assert np.mean(walk > 0.9 * curb) > 0.8
    assert np.mean(walk < 0.01) > 0.02
    # ramps, not steps, along the kerb (the cross-section is read at the nearest centreline sample)
    assert np.abs(np.diff(walk)).max() <= curb * STEP_M / RAMP_M + 1e-9


def test_ditches_and_banks_stay_within_their_bounds():
    side = straight_roadside(1)
    p, w, walk = DATA.roadside, DATA.scene.road_half_width, DATA.scene.sidewalk_width
    s = np.repeat(np.linspace(-150, 150, 600), 2)
    d = np.tile([-1.0, 1.0], 600) * (w + PARKING_M + walk + DITCH_WIDTH_M / 2)
    back = at(side, s, np.sign(d) * (w + PARKING_M + walk))
    ditch = at(side, s, d) - back
    assert ditch.min() < -0.5 * p.ditch_depth_m * 0.5 and ditch.max() <= 1e-9
    far = side.bank_height(s, np.sign(d) * 60.0)
    assert np.abs(far).max() <= p.bank_height_m + 1e-9
    assert far.max() > 0.5 and far.min() < -0.5  # both cuttings and embankments along 300 m


def test_ground_is_no_plane_in_the_sensor_frame_yet_the_returns_sample_it():
    sensor = SensorParams(beams=32, width=256)
    seq = simulate_sequence(DATA, sensor, 40, np.random.default_rng(5), sweeps=6)
    figures = elevation_figures(seq.elevation, GridSpec())
    assert figures["elevation_plane_rms_m"] > 0.15
    # ground returns (road, curbs, sidewalks, ditches and banks are all ground) lie on the elevation grid
    grid = GridSpec()
    err = []
    for img, lab, elev in zip(seq.dynamic, seq.labels, seq.elevation, strict=True):
        pts = img[lab == GROUND][:, :3]
        ix, iy, inside = grid.cell_index(pts)
        err.append(pts[inside, 2] - elev[ix[inside], iy[inside]])
    err = np.abs(np.concatenate(err))
    assert np.median(err) < 0.1 and np.percentile(err, 95) < 0.35


def test_the_drive_slows_for_bends():
    """Lateral acceleration v * yaw rate within the limit (set on the centreline; the ego's lane, 2 m off it,
    bends up to 2 / min_turn_radius_m more), and the turns of the road are still driven."""
    ego = DATA.ego
    lane = DATA.scene.road_half_width / 2
    for seed in (0, 3):
        world = build_world(DATA, SensorParams(), 300, np.random.default_rng(seed))
        pos, rate = world.poses[:, :3, 3], ego.rate_hz
        speed = np.linalg.norm(pos[2:] - pos[:-2], axis=1) / 2 * rate
        yaw = np.unwrap(np.arctan2(world.poses[:, 1, 0], world.poses[:, 0, 0]))
        lateral = speed * np.abs(yaw[2:] - yaw[:-2]) / 2 * rate
        assert lateral.max() < 1.05 * ego.max_lateral_accel * (1 + lane / ego.min_turn_radius_m)
        assert trajectory_figures(world.poses, rate)["turning_deg"] > 15
