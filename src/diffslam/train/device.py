"""Where training runs: the one place that turns the `runtime` params into a torch device.

`runtime.device` is "auto" (CUDA when available, else CPU), "cpu" or "cuda"; a runtime section without
the key means "auto". Multi-process set-up (torch.distributed) belongs here too, beside this.
"""

from __future__ import annotations

import torch

from diffslam.errors import ParamsError
from diffslam.train.distributed import local_device


def resolve_device(runtime: object) -> torch.device:
    """The torch device that `runtime` (a `RuntimeParams`) asks for; under torchrun, CUDA means this
    process's GPU, cuda:LOCAL_RANK."""
    name = str(getattr(runtime, "device", "auto"))
    if name == "auto":
        return local_device(torch.device("cuda" if torch.cuda.is_available() else "cpu"))
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ParamsError(f"runtime.device: '{name}' requested but CUDA is not available")
    return local_device(torch.device(name))
