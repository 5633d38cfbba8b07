"""A synthetic box room ray-cast from any pose (organised scans with all six degrees of freedom constrained) and
random sensor motions to register, shared by the ICP and SLAM-loss tests."""

import torch

from diffslam.data.projection import SphericalProjection
from diffslam.slam import se3

ROOM_LO, ROOM_HI = (-9.0, -7.0, -1.7), (11.0, 8.0, 4.0)
BOXES = (
    ((2.0, 1.5, -1.7), (3.5, 3.0, 0.3)),
    ((-4.0, -4.5, -1.7), (-2.5, -2.0, 1.5)),
    ((5.0, -4.0, -1.7), (6.0, -3.2, 2.5)),
)


def raycast(pose: torch.Tensor, projection: SphericalProjection) -> torch.Tensor:
    """(H, W, 3) float64 points, in the sensor frame at `pose` (sensor to world), of a box room with
    three box obstacles (all six degrees of freedom constrained)."""
    d_s = projection.ray_directions(torch.zeros(1, dtype=torch.float64))
    d = d_s @ pose[:3, :3].T
    o = pose[:3, 3]
    lo, hi = torch.tensor(ROOM_LO, dtype=torch.float64), torch.tensor(ROOM_HI, dtype=torch.float64)
    safe = torch.where(d.abs() < 1e-12, torch.full_like(d, 1e-12), d)
    t = torch.where(d > 0, (hi - o) / safe, (lo - o) / safe).amin(-1)
    for blo, bhi in BOXES:
        t1 = (torch.tensor(blo, dtype=torch.float64) - o) / safe
        t2 = (torch.tensor(bhi, dtype=torch.float64) - o) / safe
        tmin, tmax = torch.minimum(t1, t2).amax(-1), torch.maximum(t1, t2).amin(-1)
        hit = (tmax >= tmin) & (tmin > 0)
        t = torch.where(hit, torch.minimum(t, tmin), t)
    return d_s * t[..., None]


def random_pose(angle: float, translation: float, seed: int) -> torch.Tensor:
    """(4, 4) float64 sensor motion: a rotation of `angle` rad about a random, mostly vertical axis and a
    translation of `translation` m in a random direction, both drawn from `seed`."""
    g = torch.Generator().manual_seed(seed)
    axis = torch.randn(3, generator=g, dtype=torch.float64)
    axis[2] += 2.0
    direction = torch.randn(3, generator=g, dtype=torch.float64)
    return se3.from_rt(se3.so3_exp(axis / axis.norm() * angle), direction / direction.norm() * translation)
