"""A masked inpainting translator for polar range images: keep the input where it is static, inpaint the rest.

DSLR's paper architecture decodes every pixel of its output from a bottleneck code, so its translations sit at
the autoencoder's reconstruction floor, which at this project's CPU scale is a blur many times larger than the
whole effect of the dynamic objects. This translator instead predicts, per pixel, whether the pixel is dynamic
(a mask head) and what the static scene there is (an inpainting head), and composes

    output = (1 - m) * input + m * decoded,    m = 1[mask logit > 0]  (straight-through: d m / d logit = sigmoid')

so the pixels it calls static are the input exactly, and only the masked ones carry the decoder's error.
The network is a U-Net (strided-conv encoder of `stages` stages, transposed-conv decoder with the encoder's
features concatenated at every scale), so the inpainted pixels are drawn from sharp local context rather than
from a global code.

The mask head's supervision comes from the pairs: a pixel is dynamic where the dynamic and the static scan differ
by more than a tolerance in planar distance or height (`dynamic_mask_target`).

An optional validity (ray-drop) head, as in Nakashima and Kurazume (2021), predicts whether the static scan holds
a return at each pixel; where it says no, the output pixel is set to 0 (d = z = 0, the preprocessing's "no
return"), so the pixel leaves the point cloud (`drop_invalid`) instead of being smeared between a far return and
a near one. Its target is the static image's own returns (d > 0): with `range_images.preprocess.fill_holes` only
rows without any return are empty, without it every no-return pixel.
"""

from __future__ import annotations

import torch
from torch import nn

from diffslam.models.autoencoder import _bottleneck_size, _norm
from diffslam.models.params import ModelParams


def dynamic_mask_target(dynamic: torch.Tensor, static: torch.Tensor, tolerance: float) -> torch.Tensor:
    """(B, 1, h, w) float {0, 1}: the pixels where (B, 2, h, w) `dynamic` and `static` polar images differ by
    more than `tolerance` (the images' units) in planar distance or height: the mask head's target."""
    return ((dynamic - static).abs().amax(dim=1, keepdim=True) > tolerance).to(dynamic.dtype)


def fill_from_row_neighbours(images: torch.Tensor, holes: torch.Tensor) -> torch.Tensor:
    """(B, C, h, w) `images` with every pixel of the (B, 1, h, w) bool `holes` replaced by the nearest non-hole
    pixel of its row (ties to the left; a row that is all holes stays as it is): the preprocessing's hole filling
    (`fill_row_holes`), in torch, as the inpainting's starting guess (the scene behind an actor is most often
    the surface beside it: the road, a wall)."""
    b, c, h, w = images.shape
    keep = ~holes[:, 0]
    cols = torch.arange(w, device=images.device).expand(b, h, w)
    left = torch.where(keep, cols, -1).cummax(-1).values
    right = torch.where(keep, cols, w).flip(-1).cummin(-1).values.flip(-1)
    use_left = (left >= 0) & ((right >= w) | (cols - left <= right - cols))
    source = torch.where(use_left, left, right)
    source = torch.where(keep.any(-1, keepdim=True), source, cols)
    return images.gather(-1, source[:, None].expand(b, c, h, w))


def fill_with_row_chords(images: torch.Tensor, holes: torch.Tensor) -> torch.Tensor:
    """(B, 2, h, w) polar (d, z) `images` with each run of `holes` (B, 1, h, w) bool along a row bridged by the
    straight line between the run's two bounding non-hole returns, seen from above: a hole pixel's d is where its
    ray (column j at azimuth 2 pi j / w, columns evenly spaced around the sensor) meets the chord from the left
    to the right neighbour, z is interpolated along the chord. A wall behind an actor comes back straight,
    where copying the nearest return (`fill_from_row_neighbours`) would bend it into an arc around the sensor,
    which moves with the sensor and biases odometry. Runs touching the image's side, or whose chord the ray
    does not meet in front of the sensor, take the nearest return's values."""
    b, c, h, w = images.shape
    keep = ~holes[:, 0]
    cols = torch.arange(w, device=images.device).expand(b, h, w)
    left = torch.where(keep, cols, -1).cummax(-1).values
    right = torch.where(keep, cols, w).flip(-1).cummin(-1).values.flip(-1)
    nearest = fill_from_row_neighbours(images, holes)
    both = (left >= 0) & (right < w) & holes[:, 0]
    li, ri = left.clamp(0, w - 1), right.clamp(0, w - 1)
    d, z = images[:, 0], images[:, 1]
    phi = cols.to(images.dtype) * (2 * torch.pi / w)
    dl, dr = d.gather(-1, li), d.gather(-1, ri)
    pl, pr = phi.gather(-1, li), phi.gather(-1, ri)
    lx, ly, rx, ry = dl * pl.cos(), dl * pl.sin(), dr * pr.cos(), dr * pr.sin()
    ex, ey = rx - lx, ry - ly
    ux, uy = phi.cos(), phi.sin()
    denom = ux * ey - uy * ex
    t = (lx * ey - ly * ex) / torch.where(denom.abs() > 1e-9, denom, torch.ones_like(denom))
    frac = (t * ux - lx) * ex + (t * uy - ly) * ey
    frac = frac / (ex * ex + ey * ey).clamp_min(1e-12)
    ok = both & (denom.abs() > 1e-9) & (t > 0) & (frac >= 0) & (frac <= 1)
    zl, zr = z.gather(-1, li), z.gather(-1, ri)
    chord = torch.stack((t, zl + frac.clamp(0, 1) * (zr - zl)), dim=1)
    return torch.where(ok[:, None], chord, nearest)


FILLS = {"chord": fill_with_row_chords, "nearest": fill_from_row_neighbours}
"""The starting guesses of the masked pixels (`MaskedInpainter`'s `fill`)."""


def drop_invalid(images: torch.Tensor, validity_logits: torch.Tensor) -> torch.Tensor:
    """(B, C, h, w) `images` with every pixel whose (B, 1, h, w) validity logit is <= 0 set to 0 (no return)."""
    return images * (validity_logits > 0).to(images.dtype)


def compose(inputs: torch.Tensor, decoded: torch.Tensor, mask_logits: torch.Tensor) -> torch.Tensor:
    """(B, C, h, w) output: `inputs` where the (B, 1, h, w) `mask_logits` are <= 0, `decoded` where > 0.

    The hard mask is exact in the forward pass (an unmasked pixel is the input bit for bit); the backward pass
    gives the logits the sigmoid's gradient (straight-through), so reconstruction and SLAM losses on the composed
    output also train the mask."""
    soft = torch.sigmoid(mask_logits)
    mask = (mask_logits > 0).to(inputs.dtype) + (soft - soft.detach())  # exactly 0 or 1 forward
    return inputs * (1 - mask) + decoded * mask


class MaskedInpainter(nn.Module):
    """U-Net on (B, 2, h, w) polar images -> `decoded` (B, 2, h, w), mask logits (B, 1, h, w) and, with
    `validity`, validity logits (B, 1, h, w) (else None).

    `decoded` is a starting guess plus a residual whose last layer starts at zero. The guess is the input with
    the pixels the mask head calls dynamic bridged along their row (`fill`: "chord", the straight line between
    the bounding static returns, `fill_with_row_chords`; "nearest", a copy of the nearest one,
    `fill_from_row_neighbours`), so an untrained translator already removes what it masks without inventing
    geometry, and a wrongly masked static pixel takes its neighbours' surface.
    Without `residual` the guess is the inpainting (the network then learns only where to fill).

    Widths follow the autoencoder's `ModelParams`: `base_channels` at full resolution, doubled per stride-2
    stage (`stages`, so h and w must divide by 2^stages); `norm` as the autoencoder's."""

    def __init__(self, height: int, width: int, params: ModelParams, validity: bool = False, residual: bool = True,
                 fill: str = "chord", in_channels: int = 2):
        super().__init__()
        _bottleneck_size(height, width, params.stages)
        if fill not in FILLS:
            raise ValueError(f"MaskedInpainter: unknown fill {fill!r} {tuple(FILLS)}")
        self.fill = FILLS[fill]
        base = params.base_channels
        self.stem = nn.Sequential(nn.Conv2d(in_channels, base, 3, padding=1), nn.LeakyReLU(0.2, inplace=True))
        self.down = nn.ModuleList()
        self.up = nn.ModuleList()
        self.fuse = nn.ModuleList()
        for i in range(params.stages):
            c_in, c_out = base * 2**i, base * 2 ** (i + 1)
            self.down.append(nn.Sequential(nn.Conv2d(c_in, c_out, 4, stride=2, padding=1, bias=False),
                                           _norm(c_out, params), nn.LeakyReLU(0.2, inplace=True)))
            self.up.append(nn.Sequential(nn.ConvTranspose2d(c_out, c_in, 4, stride=2, padding=1, bias=False),
                                         _norm(c_in, params), nn.ReLU(inplace=True)))
            self.fuse.append(nn.Sequential(nn.Conv2d(2 * c_in, c_in, 3, padding=1, bias=False),
                                           _norm(c_in, params), nn.ReLU(inplace=True)))
        self.range_head = nn.Conv2d(base, 2, 3, padding=1) if residual else None
        if self.range_head is not None:  # decoded = the guess at the start
            nn.init.zeros_(self.range_head.weight)
            nn.init.zeros_(self.range_head.bias)
        self.mask_head = nn.Conv2d(base, 1, 3, padding=1)
        self.validity_head = nn.Conv2d(base, 1, 3, padding=1) if validity else None

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        skips = [self.stem(images)]
        for down in self.down:
            skips.append(down(skips[-1]))
        x = skips.pop()
        for i in reversed(range(len(self.up))):
            x = self.fuse[i](torch.cat((self.up[i](x), skips[i]), dim=1))
        validity = None if self.validity_head is None else self.validity_head(x)
        mask_logits = self.mask_head(x)
        guess = self.fill(images, mask_logits.detach() > 0)
        decoded = guess if self.range_head is None else guess + self.range_head(x)
        return decoded, mask_logits, validity

    def translate(self, images: torch.Tensor) -> torch.Tensor:
        """The composed output (`compose`) of (B, 2, h, w) images, without the pixels the validity head drops."""
        return self.translate_with_mask(images)[0]

    def translate_with_mask(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`translate`'s output and the (B, h, w) bool pixels it rewrote (the mask head's dynamic pixels): the
        others are the input's, bit for bit."""
        decoded, logits, validity = self(images)
        out = compose(images, decoded, logits)
        return (out if validity is None else drop_invalid(out, validity)), logits[:, 0] > 0
