"""The SLAM loss and odometry: zero at equality, finite gradients to points and weights, both modes,
the torch way-point error against evo's APE, and input errors."""

import math

import numpy as np
import pytest
import torch
from evo.core import metrics
from evo.core.trajectory import PosePath3D
from helpers.room import raycast

from diffslam.config.slam import IcpParams, LossParams, SlamParams
from diffslam.data.projection import SphericalProjection
from diffslam.errors import DataError
from diffslam.slam import odometry, se3, slam_loss
from diffslam.slam.loss import relative_se2, waypoint_error

PROJ = SphericalProjection.uniform(16, 10.0, -30.0, 128)
def _window_poses(T: int, step: float, yaw: float) -> list[torch.Tensor]:
    return [se3.from_rt(se3.so3_exp(torch.tensor([0.0, 0.0, yaw * t], dtype=torch.float64)),
                        torch.tensor([step * t, 0.1 * step * t, 0.0], dtype=torch.float64)) for t in range(T)]


def _windows(B: int = 2, T: int = 3) -> tuple[torch.Tensor, list[list[torch.Tensor]]]:
    """(B, T, H, W, 3) float32 organised scans ray-cast along B short trajectories, and their true poses."""
    poses = [_window_poses(T, 0.3 + 0.2 * b, 0.03 * (b + 1)) for b in range(B)]
    scans = torch.stack([torch.stack([raycast(p, PROJ) for p in window]) for window in poses]).float()
    return scans, poses


CONFIG = SlamParams(icp=IcpParams(iterations=8))


@pytest.mark.parametrize("pairs", ["sequential", "batched"])
@pytest.mark.parametrize("window", [1, 3])
def test_odometry_recovers_the_window_trajectories(pairs, window):
    scans, poses = _windows()
    config = IcpParams(iterations=8, pairs=pairs, window=window, association="projective",
                                      organised_normals="differences")
    est = odometry(scans, config=config, projection=PROJ)
    assert est.shape == (2, 3, 4, 4)
    assert torch.equal(est[:, 0], torch.eye(4).expand(2, 4, 4))
    for b in range(2):
        for t in range(3):
            truth = (se3.inverse(poses[b][0]) @ poses[b][t]).float()
            assert (est[b, t, :3, 3] - truth[:3, 3]).norm() < 0.02


@pytest.mark.parametrize("mode", ["waypoint", "relative_se2"])
@pytest.mark.parametrize("organised", [True, False])
def test_loss_is_zero_at_equality_and_differentiable_otherwise(mode, organised):
    scans, _ = _windows()
    config = SlamParams(icp=IcpParams(iterations=8), loss=LossParams(mode=mode))
    kwargs = {"projection": PROJ} if organised else {}
    if not organised:
        scans = scans.reshape(2, 3, -1, 3)
    valid = (scans.abs().sum(-1) > 0).float()
    assert slam_loss(scans, scans, valid, valid, config=config, **kwargs).item() == 0.0

    g = torch.Generator().manual_seed(0)
    pred = (scans + 0.05 * torch.randn(scans.shape, generator=g) * valid[..., None]).requires_grad_(True)
    weights = (valid * (0.5 + 0.5 * torch.rand(valid.shape, generator=g))).requires_grad_(True)
    loss = slam_loss(pred, scans, weights, valid, config=config, **kwargs)
    loss.backward()
    assert loss.item() > 0 and torch.isfinite(loss)
    assert torch.isfinite(pred.grad).all() and pred.grad.abs().sum() > 0
    assert torch.isfinite(weights.grad).all() and weights.grad.abs().sum() > 0
    assert (pred.grad[valid == 0] == 0).all()  # pixels without a return get no gradient


def test_implicit_backward_gives_finite_gradients_close_to_unroll():
    scans, _ = _windows(B=1)
    pred = scans * 1.02  # a uniformly scaled prediction: a wrong trajectory scale
    grads = {}
    for mode in ("unroll", "implicit"):
        p = pred.clone().requires_grad_(True)
        slam_loss(p, scans, config=SlamParams(icp=IcpParams(iterations=15, backward=mode)),
                  projection=PROJ).backward()
        grads[mode] = p.grad
    assert torch.isfinite(grads["implicit"]).all()
    cos = torch.nn.functional.cosine_similarity(grads["unroll"].flatten(), grads["implicit"].flatten(), dim=0)
    assert cos > 0.9


def test_all_zero_weights_give_a_finite_loss_and_a_warning():
    scans, _ = _windows(B=1)
    w = torch.zeros(scans.shape[:-1], requires_grad=True)
    with pytest.warns(RuntimeWarning):
        loss = slam_loss(scans, scans * 1.01, w, config=CONFIG, projection=PROJ)
    loss.backward()
    assert torch.isfinite(loss) and torch.isfinite(w.grad).all()


def _random_trajectory(seed: int, T: int = 12) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    steps = torch.randn(T - 1, 6, generator=g, dtype=torch.float64) * torch.tensor([0.5, 0.1, 0.05, 0.02, 0.02, 0.1],
                                                                                   dtype=torch.float64)
    poses = [torch.eye(4, dtype=torch.float64)]
    for xi in steps:
        poses.append(poses[-1] @ se3.se3_exp(xi))
    return torch.stack(poses)


def test_waypoint_error_equals_evo_ape_without_alignment():
    est, ref = _random_trajectory(1), _random_trajectory(2)
    weight = 3.0
    ours = float(waypoint_error(est[None], ref[None], weight)[0])
    paths = [PosePath3D(poses_se3=list(x.numpy())) for x in (ref, est)]
    trans = metrics.APE(metrics.PoseRelation.translation_part)
    trans.process_data(tuple(paths))
    rot = metrics.APE(metrics.PoseRelation.rotation_angle_rad)
    rot.process_data(tuple(paths))
    evo_value = trans.get_statistic(metrics.StatisticsType.rmse) ** 2 + weight * rot.get_statistic(
        metrics.StatisticsType.rmse) ** 2
    assert math.isclose(ours, evo_value, rel_tol=1e-9)


def test_relative_se2_reduces_steps_to_x_y_yaw():
    poses = _random_trajectory(3, T=5)
    rel = relative_se2(poses[None])[0].numpy()
    P = poses.numpy()
    for t in range(4):
        step = np.linalg.inv(P[t]) @ P[t + 1]
        assert np.allclose(rel[t], [step[0, 3], step[1, 3], math.atan2(step[1, 0], step[0, 0])])


def test_bad_shapes_raise_data_error():
    scans, _ = _windows(B=1)
    with pytest.raises(DataError, match="differ in shape"):
        slam_loss(scans, scans[:, :2], projection=PROJ)
    with pytest.raises(DataError, match="at least 2 scans"):
        slam_loss(scans[:, :1], scans[:, :1], projection=PROJ)
    with pytest.raises(DataError, match="scans"):
        odometry(torch.zeros(2, 3, 4))


def test_a_cached_reference_gives_the_same_loss():
    scans, _ = _windows(B=1)
    pred = scans * 1.01
    ref = odometry(scans, config=CONFIG.icp, projection=PROJ)
    direct = slam_loss(pred, scans, config=CONFIG, projection=PROJ)
    cached = slam_loss(pred, scans, config=CONFIG, projection=PROJ, reference=ref)
    assert torch.equal(direct, cached) and direct > 0
    with pytest.raises(DataError, match="reference"):
        slam_loss(pred, scans, config=CONFIG, projection=PROJ, reference=ref[:, :2])
