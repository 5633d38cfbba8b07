"""Mixed precision: bfloat16 autocast of the training loss on CUDA, with float32 islands where it matters.

`runtime.mixed_precision` turns it on for every `diffslam train ...` process (`configure`, called by the
CLI's launcher); the trainer wraps each batch's loss computation in `autocast(device)`. bfloat16 keeps
float32's exponent range, so no gradient scaling is needed. The SLAM loss (ICP normal equations, SE(3)
exponentials, poses in metres) would lose its accuracy in bfloat16: functions decorated with `float32`
run with autocast off and their floating tensor arguments cast to float32. On CPU, and with the flag
off, nothing changes.
"""

from __future__ import annotations

import contextlib
import functools
import logging
from collections.abc import Callable
from typing import Any, TypeVar

import torch

log = logging.getLogger(__name__)

F = TypeVar("F", bound=Callable[..., Any])

_settings = {"mixed_precision": False}
_warned: set[str] = set()


def configure(mixed_precision: bool) -> None:
    """Set this process's default (from `runtime.mixed_precision`)."""
    _settings["mixed_precision"] = bool(mixed_precision)


def enabled_by_default() -> bool:
    """The process default set by `configure` (False unless asked)."""
    return _settings["mixed_precision"]


def autocast(device: torch.device, enabled: bool) -> contextlib.AbstractContextManager:
    """bfloat16 autocast on a CUDA `device` when `enabled`; a no-op context otherwise (CPU: warned once)."""
    if not enabled:
        return contextlib.nullcontext()
    if device.type != "cuda":
        if device.type not in _warned:
            _warned.add(device.type)
            log.warning("runtime.mixed_precision applies to CUDA only; running %s in float32", device)
        return contextlib.nullcontext()
    return torch.autocast("cuda", dtype=torch.bfloat16)


def _to_float32(value: Any) -> Any:
    if isinstance(value, torch.Tensor) and value.is_floating_point():
        return value.float()
    return value


def float32(fn: F) -> F:
    """Decorator: run `fn` in float32 when called inside a CUDA autocast region; unchanged otherwise."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if not torch.is_autocast_enabled("cuda"):
            return fn(*args, **kwargs)
        with torch.autocast("cuda", enabled=False):
            return fn(*[_to_float32(a) for a in args], **{k: _to_float32(v) for k, v in kwargs.items()})

    return wrapper  # type: ignore[return-value]
