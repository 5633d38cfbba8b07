"""Ground metrics (GndNet's protocol): classification threshold, per-frame scores, averaging, MSE cells."""

import math

import numpy as np
import pytest

from diffslam.data.frame import GROUND, STATIC, UNLABELLED
from diffslam.data.grid import GridSpec
from diffslam.errors import DataError
from diffslam.metrics.ground import classify_ground, frame_scores, mean_scores

GRID = GridSpec(x_min=-2.0, x_max=2.0, y_min=-2.0, y_max=2.0, cell=1.0)


def test_points_more_than_threshold_above_the_cell_are_non_ground():
    elevation = np.zeros(GRID.shape)
    points = np.array([[0.5, 0.5, 0.1], [0.5, 0.5, 0.3], [-1.5, 1.5, -0.5], [9.0, 0.0, 0.0]])
    ground, inside = classify_ground(points, elevation, GRID)
    assert ground.tolist() == [True, False, True, False]
    assert inside.tolist() == [True, True, True, False]


def test_frame_scores_and_mse_over_ground_cells():
    true_elev = np.zeros(GRID.shape)
    pred_elev = np.zeros(GRID.shape)
    pred_elev[2, 2] = 0.5  # cell of x in [0, 1), y in [0, 1)
    pred_elev[0, 0] = 3.0  # no ground point there: left out of the MSE
    points = np.array([
        [0.5, 0.5, 0.0],   # ground, predicted ground: TP
        [0.5, 0.5, 0.6],   # static, predicted ground (0.6 < 0.5 + 0.2): FP
        [-0.5, 0.5, 0.0],  # ground, predicted ground: TP
        [-0.5, -0.5, 0.1], # ground, predicted ground: TP
        [1.5, 1.5, 1.0],   # static, non-ground: TN
        [1.5, -1.5, 0.3],  # ground, predicted non-ground: FN
        [1.5, 0.5, 0.0],   # unlabelled: dropped
    ])
    labels = np.array([GROUND, STATIC, GROUND, GROUND, STATIC, GROUND, UNLABELLED])
    s = frame_scores(points, labels, pred_elev, true_elev, GRID)
    assert math.isclose(s.iou, 3 / 5) and math.isclose(s.precision, 3 / 4) and math.isclose(s.recall, 3 / 4)
    assert math.isclose(s.mse, 0.25 / 4)  # four cells hold ground points, one is off by 0.5 m


def test_scores_are_averaged_over_frames():
    frames = [frame_scores(np.array([[0.5, 0.5, 0.0]]), np.array([GROUND]), np.zeros(GRID.shape),
                           np.zeros(GRID.shape), GRID),
              frame_scores(np.array([[0.5, 0.5, 0.0], [0.5, -0.5, 1.0]]), np.array([GROUND, GROUND]),
                           np.zeros(GRID.shape), np.ones(GRID.shape), GRID)]
    m = mean_scores(frames)
    assert math.isclose(m.iou, (1.0 + 0.5) / 2) and math.isclose(m.recall, 0.75) and math.isclose(m.mse, 0.5)


def test_bad_shapes():
    with pytest.raises(DataError, match="elevation"):
        frame_scores(np.zeros((2, 3)), np.zeros(2), np.zeros((3, 3)), np.zeros(GRID.shape), GRID)
    with pytest.raises(DataError, match="labels"):
        frame_scores(np.zeros((2, 3)), np.zeros(3), np.zeros(GRID.shape), np.zeros(GRID.shape), GRID)
    with pytest.raises(DataError, match="no frames"):
        mean_scores([])
