"""GndNet's pillars, model, loss, non-ground selection and evaluation metrics on tiny inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from diffslam.config.slam import IcpParams, SlamParams
from diffslam.data.frame import GROUND, STATIC, UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.errors import DataError, ParamsError
from diffslam.experiments.common.icp import branch_slam_params
from diffslam.experiments.gndnet.config import (
    GndNetGridParams,
    GndNetModelParams,
    GndNetParams,
    GndNetSelectionParams,
    GndNetSlamParams,
)
from diffslam.experiments.gndnet.evaluation import evaluate_frames, frame_metrics, summarise
from diffslam.experiments.gndnet.frames import crop_elevation, make_frame
from diffslam.experiments.gndnet.task import elevation_loss, nonground_weights
from diffslam.models.gndnet import GndNet
from diffslam.models.pillars import PillarFeatureNet, encode_scans, pillar_features, point_cells

GRID = GridSpec(-2.0, 2.0, -2.0, 2.0, 1.0)


def test_pillar_features_offsets_and_cells():
    pts = torch.tensor([[0.2, 0.4, -1.0, 0.5], [0.6, 0.8, -1.2, 0.1], [-1.5, 1.5, 0.0, 0.0], [5.0, 0.0, 0.0, 0.0]])
    cells = point_cells(pts, GRID, -3.0, 3.0)
    assert cells.tolist() == [2 * 4 + 2, 2 * 4 + 2, 0 * 4 + 3, -1]
    feats = pillar_features(pts[:3], cells[:3], GRID)
    assert feats.shape == (3, 9)
    torch.testing.assert_close(feats[:2, 4:7].sum(0), torch.zeros(3), atol=1e-6, rtol=0)  # offsets to the mean
    torch.testing.assert_close(feats[0, 7:9], torch.tensor([-0.3, -0.1]))                 # to the centre (0.5, 0.5)
    torch.testing.assert_close(feats[2, 7:9], torch.tensor([0.0, 0.0]))


def test_pillar_net_takes_the_max_over_a_cells_points():
    net = PillarFeatureNet(3)
    scan = torch.tensor([[0.2, 0.4, -1.0, 0.5], [0.6, 0.8, -1.2, 0.1], [0.0, 0.0, 0.0, 0.0]])  # last: no return
    batch = encode_scans([scan, scan[:1]], GRID, -3.0, 3.0)
    assert batch.features.shape[0] == 3
    image = net.eval()(batch)
    assert image.shape == (2, 3, 4, 4)
    emb = torch.relu(net.norm(net.linear(batch.features)))
    torch.testing.assert_close(image[0, :, 2, 2], emb[:2].max(0).values)
    torch.testing.assert_close(image[0].abs().sum(), image[0, :, 2, 2].abs().sum())  # every other cell empty


@pytest.mark.parametrize("size", [(40, 40), (25, 31)])
def test_gndnet_output_matches_the_grid(size):
    torch.manual_seed(0)
    grid = GridSpec(0.0, float(size[0]), 0.0, float(size[1]), 1.0)
    model = GndNet(GndNetModelParams(pillar_channels=4, widths=[4, 8, 8]))
    scans = [torch.rand(300, 4) * torch.tensor([size[0], size[1], 1.0, 1.0]) for _ in range(2)]
    out = model(encode_scans(scans, grid, -1.0, 2.0))
    assert out.shape == (2, *size) and torch.isfinite(out).all()


def test_elevation_loss_is_zero_for_a_perfect_plane_and_skips_unknown_cells():
    params = GndNetParams()
    xs = torch.arange(6.0)
    plane = (0.1 * xs[:, None] - 0.05 * xs[None, :] - 1.7).expand(2, 6, 6).clone()
    target = plane.clone()
    target[0, 0, 0] = float("nan")
    terms = elevation_loss(plane, target, params)
    assert float(terms["model"]) == pytest.approx(0.0, abs=1e-7)
    bumpy = plane.clone()
    bumpy[:, 3, 3] += 1.0
    terms = elevation_loss(bumpy, target, params)
    assert float(terms["smoothness"]) > 0 and float(terms["smoothl1"]) > 0


def test_soft_selection_has_gradient_and_hard_selection_has_exactly_zero():
    z = torch.tensor([-1.9, -1.6, -1.4, -1.2])
    h = torch.full((4,), -1.7, requires_grad=True)
    soft = nonground_weights(z, h, GndNetSelectionParams(mode="soft", tau=0.2, temperature=0.1))
    assert ((soft > 0) & (soft < 1)).all() and soft[0] < 0.5 < soft[2]
    (g_soft,) = torch.autograd.grad(soft.sum(), h)
    assert (g_soft < 0).all()  # raising the ground makes points less non-ground
    hard = nonground_weights(z, h, GndNetSelectionParams(mode="hard", tau=0.2))
    assert hard.tolist() == [0.0, 0.0, 1.0, 1.0]
    (g_hard,) = torch.autograd.grad(hard.sum(), h)
    assert torch.equal(g_hard, torch.zeros(4))


def _frame(labels):
    grid = GndNetGridParams(x_min=-2, x_max=2, y_min=-2, y_max=2, z_min=-3, z_max=3)
    points = np.array([[0.5, 0.5, -1.0, 0], [0.5, 0.5, -0.5, 0], [1.5, 1.5, -1.0, 0], [1.5, 1.5, 0.5, 0],
                       [-1.5, -1.5, -1.0, 0]], np.float32)
    elevation = np.full((4, 4), -1.0, np.float32)
    return make_frame(points, labels, elevation, grid, None, "test/0")


def test_gndnet_branch_slam_params_take_the_branch_s_association_and_keep_the_rest():
    slam = SlamParams(icp=IcpParams(association="nearest", window=1, iterations=7))
    resolved = branch_slam_params(slam, GndNetSlamParams(association="projective", pixel_window=5))
    assert (resolved.icp.association, resolved.icp.window, resolved.icp.iterations) == ("projective", 5, 7)
    assert resolved.loss == slam.loss and slam.icp.association == "nearest"  # the section itself unchanged
    with pytest.raises(ValueError, match="pixel_window must be odd"):
        GndNetSlamParams(pixel_window=4)


def test_frame_metrics_count_ground_points_and_cells():
    frame = _frame(np.array([GROUND, STATIC, GROUND, STATIC, UNLABELLED], np.int8))
    pred = torch.full((4, 4), -1.0)
    pred[3, 3] = -0.2  # too high in one ground cell: its obstacle point (z 0.5) still above, ground still below
    pred[2, 2] = -0.6  # too high: the static point at z -0.5 becomes ground
    m = frame_metrics(pred, frame, GRID, tau=0.2)
    # ground points: (0.5,0.5,-1) TP; (1.5,1.5,-1) TP; static (0.5,0.5,-0.5) FP; static (1.5,1.5,0.5) TN
    assert m["precision"] == pytest.approx(2 / 3) and m["recall"] == 1.0 and m["miou"] == pytest.approx(2 / 3)
    assert m["mse"] == pytest.approx((0.4 ** 2 + 0.8 ** 2) / 2)  # the two cells holding ground points
    unlabelled = frame_metrics(pred, _frame(None), GRID, tau=0.2)
    assert all(math.isnan(v) for v in unlabelled.values())


def test_evaluate_frames_averages_over_frames():
    frames = [_frame(np.array([GROUND, STATIC, GROUND, STATIC, UNLABELLED], np.int8))] * 3
    table = evaluate_frames(lambda fs: torch.full((len(fs), 4, 4), -1.0), frames, GRID, tau=0.2, batch_size=2)
    summary = summarise(table)
    assert summary["frames"] == 3 and summary["mse"] == 0.0 and summary["miou"] == 1.0


def test_crop_elevation_takes_the_aligned_part_and_refuses_others():
    source = GridSpec(-4.0, 4.0, -4.0, 4.0, 1.0)
    elevation = np.arange(64, dtype=np.float32).reshape(8, 8)
    crop = crop_elevation(elevation, source, GridSpec(-2.0, 2.0, -1.0, 3.0, 1.0))
    np.testing.assert_array_equal(crop, elevation[2:6, 3:7])
    with pytest.raises(ParamsError, match="cell-aligned"):
        crop_elevation(elevation, source, GridSpec(-2.5, 1.5, -1.0, 3.0, 1.0))
    with pytest.raises(ParamsError, match="cell"):
        crop_elevation(elevation, source, GridSpec(-2.0, 2.0, -2.0, 2.0, 0.5))


def test_bad_frames_are_reported_with_their_source():
    grid = GndNetGridParams(x_min=-2, x_max=2, y_min=-2, y_max=2)
    with pytest.raises(DataError, match="seq/3"):
        make_frame(np.full((4, 4), np.nan, np.float32), None, np.zeros((4, 4), np.float32), grid, None, "seq/3")
    with pytest.raises(DataError, match="no point"):
        make_frame(np.full((4, 4), 9.0, np.float32), None, np.zeros((4, 4), np.float32), grid, None, "seq/4")


def _tilted_ground_scans(rng: np.random.Generator, count: int, grid: GridSpec
                         ) -> tuple[list[torch.Tensor], torch.Tensor]:
    """Scans of ground points on planes of random tilt and height over `grid`, and their true elevation."""
    xc, yc = grid.centres()
    scans, elevation = [], []
    for _ in range(count):
        a, b, c = rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-2.0, -1.4)
        xy = rng.uniform([grid.x_min, grid.y_min], [grid.x_max, grid.y_max], size=(400, 2))
        z = a * xy[:, 0] + b * xy[:, 1] + c
        scans.append(torch.tensor(np.column_stack((xy, z, np.zeros(len(z)))), dtype=torch.float32))
        elevation.append(torch.tensor(a * xc[:, None] + b * yc[None, :] + c, dtype=torch.float32))
    return scans, torch.stack(elevation)


@pytest.mark.slow  # 250 training steps of a GndNet
def test_gndnet_learns_the_elevation_of_tilted_planes_better_than_a_constant():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    grid = GridSpec(-4.0, 4.0, -4.0, 4.0, 1.0)
    scans, truth = _tilted_ground_scans(rng, 32, grid)
    test_scans, test_truth = _tilted_ground_scans(rng, 8, grid)
    model = GndNet(GndNetModelParams(pillar_channels=8, widths=[8, 16]))
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    params = GndNetParams()
    for step in range(250):
        idx = [(step * 4 + k) % len(scans) for k in range(4)]
        loss = elevation_loss(model(encode_scans([scans[i] for i in idx], grid, -6.0, 4.0)), truth[idx], params)
        optimiser.zero_grad()
        loss["model"].backward()
        optimiser.step()
    with torch.no_grad():
        pred = model.eval()(encode_scans(test_scans, grid, -6.0, 4.0))
    mse = float(((pred - test_truth) ** 2).mean())
    constant = float(((truth.mean() - test_truth) ** 2).mean())
    assert mse < 0.5 * constant
