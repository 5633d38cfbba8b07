"""Bad and degenerate input gives the same error or warning from both ICP solvers ('compiled': Open3D here, 'torch'):
non-finite points or weights and wrong shapes raise `DataError`; too few correspondences, a plane and a
corridor warn, with a finite transform and finite gradients."""

import pytest
import torch

from diffslam.config.slam import IcpParams
from diffslam.errors import DataError
from diffslam.slam import icp

SOLVERS = ["compiled", "torch"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_plane_warns_and_still_solves_its_normal_direction(solver):
    g = torch.Generator().manual_seed(0)
    plane = torch.cat((torch.rand(400, 2, generator=g) * 10, torch.zeros(400, 1)), dim=1)[None]
    src = plane.clone().requires_grad_(True)
    with pytest.warns(RuntimeWarning, match="degenerate"):
        result = icp(src, plane + torch.tensor([0.1, 0.0, 0.05]), config=IcpParams(solver=solver))
    result.transform.sum().backward()
    assert torch.isfinite(result.transform).all() and torch.isfinite(src.grad).all()
    assert abs(float(result.transform[0, 2, 3].detach()) - 0.05) < 1e-4


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_corridor_warns(solver):
    """Two walls (x = -3, 3 m; z 1.5-3.5 m) and a floor strip along y, more than a normal neighbourhood
    apart (so that no normal mixes two planes): the motion along the corridor is unconstrained."""
    g = torch.Generator().manual_seed(1)
    y = torch.rand(3, 600, generator=g) * 20
    u = torch.rand(3, 600, generator=g) * 2
    walls = [torch.stack((torch.full_like(y[0], -3.0), y[0], u[0] + 1.5), -1),
             torch.stack((torch.full_like(y[1], 3.0), y[1], u[1] + 1.5), -1),
             torch.stack((u[2] - 1, y[2], torch.zeros_like(y[2])), -1)]
    corridor = torch.cat(walls)[None]
    src = corridor.clone().requires_grad_(True)
    with pytest.warns(RuntimeWarning, match="degenerate"):
        result = icp(src, corridor + torch.tensor([0.05, 0.3, 0.02]), config=IcpParams(solver=solver))
    result.transform.sum().backward()
    assert torch.isfinite(result.transform).all() and torch.isfinite(src.grad).all()


@pytest.mark.parametrize("solver", SOLVERS)
def test_too_few_correspondences_warn(solver):
    g = torch.Generator().manual_seed(0)
    few = torch.randn(1, 5, 3, generator=g)
    with pytest.warns(RuntimeWarning, match="fewer than 6"):
        assert torch.isfinite(icp(few, few + 0.01, config=IcpParams(solver=solver)).transform).all()
    cloud = torch.randn(1, 200, 3, generator=g) * 5
    w = torch.zeros(1, 200, requires_grad=True)
    with pytest.warns(RuntimeWarning, match="fewer than 6"):
        result = icp(cloud, cloud + 0.1, w, config=IcpParams(solver=solver))
    result.transform.sum().backward()
    assert torch.equal(result.transform[0], torch.eye(4)) and torch.isfinite(w.grad).all()
    far = torch.randn(1, 200, 3, generator=g)
    with pytest.warns(RuntimeWarning, match="fewer than 6"):  # nothing within max_distance
        assert torch.equal(icp(far, far + 50.0, config=IcpParams(solver=solver)).transform[0], torch.eye(4))


@pytest.mark.parametrize("solver", SOLVERS)
def test_bad_input_raises_data_error(solver):
    params = IcpParams(solver=solver)
    with pytest.raises(DataError, match="source"):
        icp(torch.zeros(1, 10, 2), torch.zeros(1, 10, 3), config=params)
    bad = torch.randn(1, 10, 3)
    bad[0, 0, 0] = float("nan")
    with pytest.raises(DataError, match="target: points hold NaN"):
        icp(torch.randn(1, 10, 3), bad, config=params)
    with pytest.raises(DataError, match="source: points hold NaN"):
        icp(bad, torch.randn(1, 10, 3), config=params)
    inf = torch.ones(1, 10)
    inf[0, 3] = float("inf")
    with pytest.raises(DataError, match="weights hold NaN or inf"):
        icp(torch.randn(1, 10, 3), torch.randn(1, 10, 3), inf, config=params)
    with pytest.raises(DataError, match="weights"):
        icp(torch.randn(1, 10, 3), torch.randn(1, 10, 3), torch.ones(1, 9), config=params)
    with pytest.raises(DataError, match="source has 2 scans but target has 1"):
        icp(torch.randn(2, 10, 3), torch.randn(1, 10, 3), config=params)
