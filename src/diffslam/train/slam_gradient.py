"""How the SLAM term's gradient joins the model term's on a SLAM batch (`TrainingParams.slam_gradient`):

- "sum":     g = g_model + gamma * g_slam, from one backward of L_model + gamma * L_slam (the paper's rule,
             the default).
- "cap":     g = g_model + c * gamma * g_slam with c = min(1, r |g_model| / |gamma g_slam|), r = slam_grad_ratio:
             the SLAM term may steer the step but never outweigh the model term by more than r.
- "balance": g = g_model + gamma * r |g_model| / |g_slam| * g_slam: the SLAM gradient always has gamma * r
             times the model gradient's norm (gamma becomes a dimensionless ratio).

Why "cap" exists: measured on the autoencoder at gamma = 1, L_slam is 36-120 x L_model and its gradient 143-309 x
the model gradient, so one SLAM epoch inflated Adam's second-moment estimates about 15 x, which then shrank the
following model-only steps for about a thousand steps. Why it is not the default: it needs the two gradients
apart, a second backward pass through the whole network on every SLAM step, which alone costs about half a
baseline epoch (AE_lidar's SLAM epoch 2.04 x a baseline epoch under "cap", 1.46 x under "sum", docs/icp.md),
while the gamma-selection stage picks gamma on the validation block under the rule in force, so a gamma whose
SLAM gradient wrecks the optimiser loses there.

"cap" and "balance" need the two gradients apart: `separate_gradients` takes them with `torch.autograd.grad`
(under torch.distributed each is averaged over the ranks by hand, so the norms are global), and
`combine` forms the step's gradient. At gamma = 0 every mode gives g_model exactly (adding zeros is exact),
which keeps the matched control bit-identical to the baseline.
"""

from __future__ import annotations

import logging
import math

import torch
import torch.distributed as dist

from diffslam.train.distributed import DistContext

log = logging.getLogger(__name__)
MODES = ("sum", "cap", "balance")


def _norm(grads: list[torch.Tensor]) -> float:
    return math.sqrt(sum(float(g.double().pow(2).sum()) for g in grads))


def separate_gradients(model_loss: torch.Tensor, slam_loss: torch.Tensor, params: list[torch.Tensor],
                       ctx: DistContext | None = None) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """(g_model, g_slam): the gradients of the two terms on `params` (zeros where a term does not reach a
    parameter), each averaged over the ranks under torch.distributed."""
    def grads(loss: torch.Tensor, retain: bool) -> list[torch.Tensor]:
        out = torch.autograd.grad(loss, params, retain_graph=retain, allow_unused=True)
        return [torch.zeros_like(p) if g is None else g for g, p in zip(out, params, strict=True)]

    g_model, g_slam = grads(model_loss, True), grads(slam_loss, False)
    if ctx is not None and ctx.active:
        for g in (*g_model, *g_slam):
            dist.all_reduce(g)
            g /= ctx.world_size
    return g_model, g_slam


def slam_scale(g_model: list[torch.Tensor], g_slam: list[torch.Tensor], gamma: float, mode: str,
               ratio: float) -> tuple[float, dict[str, float]]:
    """The factor s of g = g_model + s * g_slam for `mode` ("cap" or "balance"), and statistics of the batch:
    `slam_grad_ratio` (|g_slam| / |g_model|, unweighted) and `slam_grad_scale` (s / gamma: 1 when the cap
    does not bite; NaN at gamma = 0). A non-finite SLAM gradient is left out of the step (s = 0, with a
    warning) rather than spoiling the weights."""
    if mode not in ("cap", "balance"):
        raise ValueError(f"slam_scale: mode {mode!r} is not 'cap' or 'balance'")
    model_norm, slam_norm = _norm(g_model), _norm(g_slam)
    raw = slam_norm / model_norm if model_norm > 0 else math.inf
    if not math.isfinite(slam_norm):
        log.warning("non-finite SLAM gradient in a batch; the step uses the model gradient alone")
        scale = 0.0
    elif gamma == 0 or slam_norm == 0:
        scale = 0.0
    elif mode == "cap":
        scale = gamma * min(1.0, ratio * model_norm / (gamma * slam_norm))
    else:
        scale = gamma * ratio * model_norm / slam_norm
    return scale, {"slam_grad_ratio": raw, "slam_grad_scale": scale / gamma if gamma > 0 else math.nan}


def combine(g_model: list[torch.Tensor], g_slam: list[torch.Tensor], scale: float) -> list[torch.Tensor]:
    """g_model + scale * g_slam, parameter by parameter; g_model itself when scale is 0."""
    if scale == 0:
        return g_model
    return [gm + scale * gs for gm, gs in zip(g_model, g_slam, strict=True)]
